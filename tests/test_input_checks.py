"""Every keyword of the public entry points is checked by type and range before any work (ValueError naming it)."""

import numpy as np
import pytest
from conftest import no_time_loop

import sandsim
from sandsim.input_checks import check_bool, check_numbers, check_viscosity
from sandsim.scenes import charge, gas_verification, slug
from sandsim.solver.mesh import ArtificialViscosity


def _refused(call, *needles):
    with no_time_loop(), pytest.raises(ValueError) as info:
        call()
    message = str(info.value)
    for needle in needles:
        assert needle in message, message
    return message


# --- charge --------------------------------------------------------------------------------

@pytest.mark.parametrize("kw, needles", [
    (dict(gas_viscosity=ArtificialViscosity(-1, 2)), ["gas_viscosity.linear=-1", "[0.0, 10.0]"]),
    (dict(sand_viscosity=ArtificialViscosity(0.2, 101)), ["sand_viscosity.quadratic=101", "[0.0, 100.0]"]),
    (dict(gas_viscosity=(0.2, 2.0)), ["gas_viscosity=(0.2, 2.0)", "ArtificialViscosity"]),
    (dict(settings={"cfl": 0.3}), ["settings={'cfl': 0.3}", "SolverSettings"]),
    (dict(settings=sandsim.SolverSettings(cfl=2.0)), ["cfl=2.0", "(0.0, 1.0]"]),
    (dict(standoffs="0.1"), ["standoffs='0.1'", "sequence of real numbers"]),
    (dict(standoffs=[True]), ["standoffs[0]=True", "real number"]),
    (dict(standoffs=[]), ["standoffs=[]"]),
    (dict(standoffs=[0.1, np.nan]), ["standoffs[1]=nan"]),
    (dict(standoffs=[-0.1]), ["standoffs[0]=-0.1", "(0.0, inf)"]),
    (dict(standoffs=[0.1, 0.1]), ["distinct"]),
    (dict(t_bin=1.0), ["t_bin=1.0", "1/2 of the earliest arrival at the nearest gauge", "(0, 1.43e-05]"]),
    (dict(t_bin=0.0), ["t_bin=0.0"]),
    (dict(t_end=-1.0), ["t_end=-1.0"]),
    (dict(n_snapshots=-1), ["n_snapshots=-1"]),
    (dict(n_snapshots=2.5), ["n_snapshots=2.5", "integer"]),
    (dict(charge_mass=0.0), ["charge_mass=0.0"]),
    (dict(charge_mass=1e5), ["charge_mass=100000.0", "1000.0"]),
    (dict(charge_mass=True), ["charge_mass=True"]),
    (dict(gamma=0.9), ["gamma=0.9"]),
    (dict(shell_thickness=-0.1), ["shell_thickness=-0.1"]),
    (dict(n_elements_gas=1), ["n_elements_gas=1"]),
    (dict(n_elements_sand=10**6), ["n_elements_sand=1000000"]),
    (dict(n_elements_air=100), ["n_elements_air=100", "bare"]),
    (dict(cfl=0.0), ["cfl=0.0"]),
    (dict(wall_time_limit=0.0), ["wall_time_limit=0.0"]),
    (dict(stop="never"), ["stop='never'"]),
    (dict(rho_init="0.6"), ["rho_init='0.6'"]),
    (dict(e=2.0), ["e=2.0"]),
    (dict(kappa=-1.0), ["kappa"]),
    (dict(colour="red"), ["colour"]),
])
def test_charge_keywords(kw, needles):
    _refused(lambda: charge.build_charge("wet", **kw), *needles)


@pytest.mark.parametrize("kw, needles", [
    (dict(air="air"), ["air='air'", "GasParameters"]),
    (dict(tnt="tnt"), ["tnt='tnt'"]),
    (dict(n_elements_air=1), ["n_elements_air=1"]),
    (dict(rho_init=0.6), ["do not apply to shell='bare'"]),
])
def test_bare_charge_keywords(kw, needles):
    _refused(lambda: charge.build_charge("bare", standoffs=[0.1], **kw), *needles)


def test_viscosity_that_doubled_the_impulse_is_refused():
    """ArtificialViscosity(-1, 2) used to run and double I_s; it is refused by run_charge too."""
    _refused(lambda: sandsim.run_charge("wet", gas_viscosity=ArtificialViscosity(-1, 2)), "gas_viscosity")


# --- slug ----------------------------------------------------------------------------------

@pytest.mark.parametrize("kw, needles", [
    (dict(viscosity=ArtificialViscosity(-0.1, 0.0)), ["viscosity.linear=-0.1"]),
    (dict(viscosity="none"), ["viscosity='none'", "ArtificialViscosity"]),
    (dict(settings="fast"), ["settings='fast'", "SolverSettings"]),
    (dict(record_profiles="no"), ["record_profiles='no'", "True or False"]),
    (dict(record_profiles=1), ["record_profiles=1"]),
    (dict(t_bin=1.0), ["t_bin=1.0", "1/20 of the slug's pulse estimate", "(0, 2.507e-06]"]),
    (dict(t_bin=-1e-6), ["t_bin=-1e-06"]),
    (dict(v0=0.0), ["v0=0.0"]),
    (dict(v0="500"), ["v0='500'"]),
    (dict(mass_per_area=-8.0), ["mass_per_area=-8.0"]),
    (dict(n_elements=1), ["n_elements=1"]),
    (dict(n_elements=40.0), ["n_elements=40.0", "integer"]),
    (dict(cfl=1.5), ["cfl=1.5"]),
    (dict(wall_time_limit=-1.0), ["wall_time_limit=-1.0"]),
    (dict(stop="time"), ["t_end"]),
    (dict(t_end=0.0), ["t_end=0.0"]),
    (dict(sand="sand"), ["sand='sand'"]),
    (dict(colour="red"), ["colour"]),
])
def test_slug_keywords(kw, needles):
    _refused(lambda: slug.build_slug(**kw), *needles)


def test_slug_accepts_a_t_bin_at_the_bound():
    bound = slug.T_BIN_MAX_FRACTION * slug.pulse_estimate(sandsim.SAND_SECTION4.replace(rho_init=0.1, e=0.9), 8.0,
                                                          500.0)
    assert slug.build_slug(t_bin=bound, n_elements=8).recorder.t_bin == bound


# --- SolverSettings ----------------------------------------------------------------------------

@pytest.mark.parametrize("kw, needle", [
    (dict(cfl=0.0), "cfl=0.0"), (dict(cfl="0.5"), "cfl='0.5'"), (dict(dt_growth=1.0), "dt_growth=1.0"),
    (dict(volume_limit=2.0), "volume_limit=2.0"), (dict(stiff_volume_fraction=0.0), "stiff_volume_fraction=0.0"),
    (dict(stiff_volume_fraction=1.5), "stiff_volume_fraction=1.5"), (dict(dt_min=0.0), "dt_min=0.0"),
    (dict(dt_min=2.0), "dt_min=2.0"),
    (dict(max_steps=0), "max_steps=0"), (dict(max_steps=1.5), "max_steps=1.5"), (dict(max_steps=2**60), "max_steps"),
    (dict(merge_dt=-1.0), "merge_dt=-1.0"), (dict(implicit_bagnold="yes"), "implicit_bagnold='yes'"),
    (dict(skip_free_flight=0), "skip_free_flight=0"), (dict(wall_time_limit=float("inf")), "wall_time_limit=inf"),
    (dict(wall_time_limit=0.0), "wall_time_limit=0.0"),
])
def test_solver_settings_fields(kw, needle):
    with pytest.raises(ValueError, match=needle.replace("(", r"\(").replace("[", r"\[")):
        sandsim.SolverSettings(**kw).validate()


def test_default_settings_are_valid():
    assert sandsim.SolverSettings().validate().wall_time_limit == 3600.0


# --- Sod and Noh -------------------------------------------------------------------------------

@pytest.mark.parametrize("run", [gas_verification.run_sod, gas_verification.run_noh])
@pytest.mark.parametrize("kw, needle", [
    (dict(n_elements=2), "n_elements=2"), (dict(n_elements=10**7), "n_elements=10000000"),
    (dict(t_end=0.0), "t_end=0.0"), (dict(t_end=1e3), "t_end=1000.0"), (dict(gamma=1.0), "gamma=1.0"),
    (dict(viscosity=None), "viscosity=None"), (dict(viscosity=ArtificialViscosity(0, -1)), "viscosity.quadratic=-1"),
    (dict(settings="fast"), "settings='fast'"), (dict(settings=sandsim.SolverSettings(cfl=0)), "cfl=0"),
])
def test_gas_verification_keywords(run, kw, needle):
    _refused(lambda: run(**kw), needle)


def test_sod_needs_an_even_mesh_and_noh_a_positive_radius():
    _refused(lambda: gas_verification.run_sod(n_elements=5), "n_elements=5", "even")
    _refused(lambda: gas_verification.run_noh(radius=0.0), "radius=0.0")


# --- the helpers -------------------------------------------------------------------------------

def test_helpers():
    assert check_numbers("s", (0.1, np.float64(0.2))) == [0.1, 0.2]
    assert check_numbers("s", 0.3) == [0.3]
    for bad in ("0.1", b"0.1", [True], np.array([True]), None, {0.1: 1}, [[0.1]], 7j):
        with pytest.raises(ValueError, match="s"):
            check_numbers("s", bad)
    assert check_bool("b", np.True_) is True
    for bad in ("no", 0, 1, None):
        with pytest.raises(ValueError, match="True or False"):
            check_bool("b", bad)
    assert check_viscosity("v", ArtificialViscosity(0.0, 0.0)).linear == 0.0


@pytest.mark.parametrize("gamma", [1.05, 1.1, 1.4, 3.0])
def test_default_t_bin_is_valid_for_every_gamma_of_the_robustness_range(gamma):
    """The t_bin bound must not refuse the scenes' own default output interval (1 µs)."""
    from sandsim.scenes import charge

    charge.build_charge("bare", gamma=gamma, n_elements_gas=20, n_elements_air=200)
    for shell in ("dry", "wet"):
        charge.build_charge(shell, gamma=gamma, n_elements_gas=20, n_elements_sand=40)
