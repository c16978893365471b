"""The kernel against an independent explicit solver of the same model (sandsim.quality.naive_slug)."""

import pytest

import sandsim
from sandsim.quality.naive_slug import run_naive_slug


@pytest.mark.parametrize("rho_init,e,v0", [(0.1, 0.9, 1000.0), (0.6, 0.9, 500.0), (0.6, 0.01, 500.0)])
def test_kernel_and_explicit_loop_agree_on_the_impulse(rho_init, e, v0):
    """I_t/I_0 of the kernel at its defaults and of the explicit loop (explicit Bagnold stress, no shared
    solver code) at 120 elements agree within 0.2 % (measured: 0.003-0.05 %); a wrong stress, wall or stop
    test in either would show here."""
    kernel = float(sandsim.run_slug(rho_init, e, v0, record_profiles=False).I_ratio)
    loop = run_naive_slug(rho_init, e, v0, n_elements=120)["I_ratio"]
    assert kernel == pytest.approx(loop, rel=2e-3)


def test_explicit_loop_refuses_bad_input():
    with pytest.raises(ValueError, match="rho_init=0.9"):
        run_naive_slug(rho_init=0.9)
    with pytest.raises(ValueError, match="n_elements=3"):
        run_naive_slug(n_elements=3)


DENSE_FAST = dict(rho_init=0.6, e=0.9, v0=1000.0)
"""The most viscous section 4 case: the Bagnold relaxation time ρ Δx²/μ at impact is 1e-5 of the elastic step at
480 elements and falls as Δx² relative to it."""
DENSE_FAST_CONVERGED = 1.55516
"""I_t/I_0 of the explicit loop for ``DENSE_FAST``: 1.555501, 1.555265, 1.555162, 1.555163 at 120-960 elements."""


@pytest.mark.slow
@pytest.mark.parametrize("cfl", [0.25, pytest.param(0.5, marks=pytest.mark.xfail(
    strict=True, reason="known: at the default CFL the implicit Bagnold step under-dissipates on meshes finer than "
                        "the default (I_t/I_0 +0.19 % at 960 elements, +0.33 % at 1920; p_peak -6.6 %, -12 %)"))])
def test_fine_dense_fast_slug_against_the_explicit_loop(cfl):
    """The dense e = 0.9 slug at 1000 m/s on 960 elements against the explicit loop's converged I_t/I_0
    (``DENSE_FAST_CONVERGED``; its 480 and 960 levels agree to 1e-6), within 0.05 %.  Measured: CFL 0.25
    -0.004 %, CFL 0.1 -0.006 %; the default CFL 0.5 +0.19 % (strict xfail: a fix turns it into a failure that
    asks for this test to be updated).  At the default 480 elements CFL 0.5 gives +0.03 %."""
    ds = sandsim.run_slug(**DENSE_FAST, n_elements=960, cfl=cfl, record_profiles=False)
    assert float(ds.I_ratio) == pytest.approx(DENSE_FAST_CONVERGED, rel=5e-4)
