"""Parameter presets with the paper's values (Deshpande et al. 2009).

``SandParameters`` holds one granular material (§3); ``GasParameters`` one
ideal gas (Eqs. 5.1-5.2).  All values SI.
"""

from dataclasses import asdict, dataclass, replace

from ..input_checks import check_choice, check_positive, check_range
from .granular import RHO_BAR_MAX
from .ideal_gas import gas_pressure

CONSOLIDATION_MODELS = ("elastic", "drucker_prager")


@dataclass(frozen=True)
class SandParameters:
    """A granular aggregate of mono-sized spheres (§3, Eqs. 3.8-3.24, App. B1).

    Attributes
    ----------
    rho_init : initial relative density ρ̄_init [1], in (0, ρ̄_crit]
    e : coefficient of restitution [1], in (0, 1] (Eqs. 3.3, 3.20)
    rho_solid : particle (solid) density ρ [kg m-3]
    diameter : particle diameter D [m]
    rho_crit : critical relative density ρ̄_crit [1], in (0, 0.74)
    alpha, beta : Bagnold parameters [1] (Eq. 3.15)
    kappa : consolidation bulk modulus κ [Pa] (Eq. 3.23)
    pore_fluid_density : density of a fluid filling the voids [kg m-3];
        0 for dry sand, 1000 for water-saturated sand (§5.2).  It adds inertia
        (the element mass) but no stress.
    consolidation : "elastic" (Eq. 3.23) or "drucker_prager" (App. B1)
    youngs_modulus, poisson_ratio, yield_strength, friction, ref_strain_rate,
    rate_exponent : App. B1 parameters E, ν, σ0, the friction constant 𝓘, ε̇0, m
    """

    rho_init: float = 0.1
    e: float = 0.9
    rho_solid: float = 2700.0
    diameter: float = 200e-6
    rho_crit: float = 0.65
    alpha: float = 0.1
    beta: float = 0.3
    kappa: float = 1.7e9
    pore_fluid_density: float = 0.0
    consolidation: str = "elastic"
    youngs_modulus: float = 2.55e9
    poisson_ratio: float = 0.25
    yield_strength: float = 1.0e6
    friction: float = 1.0
    ref_strain_rate: float = 1.0e3
    rate_exponent: float = 10.0

    @property
    def smeared_density(self):
        """Initial mixture density ρ̄_init ρ + (1 - ρ̄_init) ρ_fluid [kg m-3] (§5.2)."""
        return self.rho_init * self.rho_solid + (1.0 - self.rho_init) * self.pore_fluid_density

    def replace(self, **changes):
        return replace(self, **changes)

    def as_dict(self):
        return asdict(self)

    def validate(self):
        """Raise ValueError naming the first bad parameter."""
        check_range("rho_crit", self.rho_crit, 0.0, RHO_BAR_MAX, high_open=True)
        check_range("rho_init", self.rho_init, 0.0, self.rho_crit)
        check_range("e", self.e, 0.0, 1.0)
        check_positive("rho_solid", self.rho_solid)
        check_positive("diameter", self.diameter)
        check_positive("alpha", self.alpha)
        check_positive("beta", self.beta)
        check_positive("kappa", self.kappa)
        check_range("pore_fluid_density", self.pore_fluid_density, 0.0, self.rho_solid, low_open=False)
        check_choice("consolidation", self.consolidation, CONSOLIDATION_MODELS)
        if self.consolidation == "drucker_prager":
            from .drucker_prager import check_dp_parameters

            check_dp_parameters(
                self.youngs_modulus,
                self.poisson_ratio,
                self.yield_strength,
                self.friction,
                self.ref_strain_rate,
                self.rate_exponent,
            )
        return self


@dataclass(frozen=True)
class GasParameters:
    """An ideal gas, Eqs. 5.1-5.2: density ρ, specific energy E, γ and p_a."""

    density: float
    specific_energy: float
    gamma: float = 1.4
    ambient_pressure: float = 0.0

    @property
    def pressure(self):
        """Gas pressure (γ-1) ρ E without the p_a offset [Pa] (Eq. 5.1)."""
        return gas_pressure(self.density, self.specific_energy, self.gamma)

    def replace(self, **changes):
        return replace(self, **changes)

    def as_dict(self):
        return asdict(self)

    def validate(self, prefix=""):
        check_positive(prefix + "density", self.density)
        check_range(prefix + "specific_energy", self.specific_energy, 0.0, float("inf"), low_open=False,
                    high_open=True)
        check_range(prefix + "gamma", self.gamma, 1.0, 5.0)
        check_range(prefix + "ambient_pressure", self.ambient_pressure, 0.0, float("inf"), low_open=False,
                    high_open=True)
        return self


SAND_SECTION4 = SandParameters()
"""§4 slug sand: D = 200 µm, ρ = 2700, ρ̄_crit = 0.65, α = 0.1, β = 0.3, κ = 1.7 GPa."""

DRY_SAND_SECTION5 = SandParameters(rho_init=0.6, e=0.9, rho_crit=0.6, kappa=1.7e9)
"""§5.2 dry shell: ρ̄_init = ρ̄_crit = 0.6, smeared density 1620 kg m-3, κ = 1.7 GPa."""

WET_SAND_SECTION5 = SandParameters(rho_init=0.6, e=0.9, rho_crit=0.6, kappa=10.7e9, pore_fluid_density=1000.0)
"""§5.2 water-saturated shell: smeared density 2020 kg m-3, κ = 10.7 GPa."""

TNT_SECTION5 = GasParameters(density=1600.0, specific_energy=4.2e6, gamma=1.4, ambient_pressure=0.1e6)
"""§5.2 detonation products (Brode sphere): ρ = 1600, E = 4.2 MJ/kg, p_a = 0.1 MPa; γ = 1.4.

The paper does not state γ of the products; 1.4 (Brode's sphere, initial pressure
2.7 GPa) reproduces its §5 numbers, and γ = 3 makes the wet shell spall instead of clump."""

AIR_SECTION5 = GasParameters(density=1.19, specific_energy=210e3, gamma=1.4, ambient_pressure=0.0)
"""§5.3 ambient air at 20 °C: ρ = 1.19, E = 210 kJ/kg, γ = 1.4, p_a = 0."""

PRESETS = {
    "sand_section4": SAND_SECTION4,
    "dry_sand_section5": DRY_SAND_SECTION5,
    "wet_sand_section5": WET_SAND_SECTION5,
    "tnt_section5": TNT_SECTION5,
    "air_section5": AIR_SECTION5,
}
