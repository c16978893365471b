"""Building a 1D Lagrangian problem: bodies of elements on a staggered mesh.

A problem is a list of bodies ordered outward along x (or r).  Each body is a
contiguous run of elements of one material.  Neighbouring bodies have their own
nodes at the shared interface, joined by a compression-only contact.  Node
masses are lumped by the dual cell of each node (halfway points in x, or in r
for spherical meshes, so that ∑ node mass = ∑ element mass exactly).
"""

from dataclasses import dataclass

import numpy as np

from ..materials.granular import bagnold_g, bagnold_prefactor, critical_volume_ratio, linear_concentration
from ..materials.ideal_gas import gas_pressure, gas_sound_speed_squared
from ..materials.presets import GasParameters, SandParameters
from . import kernel as K


@dataclass(frozen=True)
class ArtificialViscosity:
    """von Neumann-Richtmyer quadratic + Landshoff linear viscosity coefficients.

    q = ρ (quadratic Δv² + linear c |Δv|) for a compressing element (Δv < 0).
    ``quadratic`` is the square of the classical c_0 (1.5² ≈ 2 spreads a shock
    over about three elements); ``linear`` damps post-shock ringing.
    """

    linear: float = 0.0
    quadratic: float = 0.0

    @property
    def active(self):
        return self.linear > 0.0 or self.quadratic > 0.0


NO_VISCOSITY = ArtificialViscosity(0.0, 0.0)
GAS_VISCOSITY = ArtificialViscosity(linear=0.1, quadratic=2.0)
SAND_VISCOSITY = ArtificialViscosity(linear=0.1, quadratic=2.0)


def material_row(material, viscosity=NO_VISCOSITY):
    """One row of the kernel's material table for a sand or a gas."""
    row = np.zeros(K.N_MAT_COLUMNS)
    row[K.M_Q_LINEAR] = viscosity.linear
    row[K.M_Q_QUADRATIC] = viscosity.quadratic
    if isinstance(material, GasParameters):
        row[K.M_TYPE] = K.TYPE_GAS
        row[K.M_GAMMA] = material.gamma
        row[K.M_P_AMBIENT] = material.ambient_pressure
        return row
    if not isinstance(material, SandParameters):
        raise TypeError(f"material={material!r} must be SandParameters or GasParameters")
    row[K.M_TYPE] = K.TYPE_GRANULAR
    row[K.M_RHO_SOLID] = material.rho_solid
    row[K.M_RHO_INIT] = material.rho_init
    row[K.M_RHO_CRIT] = material.rho_crit
    row[K.M_G_PREFACTOR] = bagnold_prefactor(material.e, material.rho_solid, material.diameter)
    row[K.M_ALPHA] = material.alpha
    row[K.M_BETA] = material.beta
    row[K.M_KAPPA] = material.kappa
    row[K.M_CRIT_RATIO] = critical_volume_ratio(material.rho_init, material.rho_crit)
    row[K.M_G_CRIT] = bagnold_g(linear_concentration(material.rho_crit), row[K.M_G_PREFACTOR])
    if material.consolidation == "drucker_prager":
        from ..materials.drucker_prager import dp_wave_speed_modulus

        row[K.M_CONSOLIDATION] = 1.0
        row[K.M_DP_E] = material.youngs_modulus
        row[K.M_DP_NU] = material.poisson_ratio
        row[K.M_DP_SIGMA0] = material.yield_strength
        row[K.M_DP_FRICTION] = material.friction
        row[K.M_DP_EPS0] = material.ref_strain_rate
        row[K.M_DP_M] = material.rate_exponent
        row[K.M_DP_MODULUS] = dp_wave_speed_modulus(material.youngs_modulus, material.poisson_ratio)
    return row


@dataclass
class Body:
    """A contiguous run of elements of one material."""

    name: str
    material: object
    nodes: np.ndarray  # initial node positions, increasing
    velocity: np.ndarray  # initial node velocities
    viscosity: ArtificialViscosity = NO_VISCOSITY
    density: float = 0.0  # element mass density (mixture density for sand)
    specific_energy: float = 0.0  # gas only
    fixed_first_node: bool = False  # symmetry centre / fixed wall at the inner end
    fixed_last_node: bool = False


@dataclass
class Mesh:
    """The kernel's state for a set of bodies; ``nodes`` and ``elements`` are mutated by the solver.

    spherical : the geometry (False: planar)
    descriptions : the :class:`Body` list it was built from, ordered outward
    materials : the material table, one row per body (:func:`material_row`)
    nodes, elements, bodies : :class:`kernel.Nodes`, :class:`kernel.Elements`, :class:`kernel.Bodies`
    """

    spherical: bool
    descriptions: list
    materials: np.ndarray
    nodes: K.Nodes
    elements: K.Elements
    bodies: K.Bodies

    @property
    def n_elements(self):
        return int(self.elements.mass.shape[0])

    def body_elements(self, b):
        """Slice of body ``b``'s elements."""
        return slice(int(self.bodies.first_el[b]), int(self.bodies.last_el[b]) + 1)

    def body_nodes(self, b):
        """Slice of body ``b``'s nodes."""
        left = self.elements.left
        return slice(int(left[self.bodies.first_el[b]]), int(left[self.bodies.last_el[b]]) + 2)

    def trim(self, n_el):
        """Drop the elements and nodes beyond the first ``n_el`` (after merging removed some)."""
        n_nodes = n_el + self.bodies.first_el.shape[0]
        self.nodes = K.Nodes(*(a[:n_nodes] for a in self.nodes))
        per_element = {name: getattr(self.elements, name)[:n_el] for name in K.Elements._fields}
        per_element["origin"] = self.elements.origin[: n_el + 1]
        per_element["cumulative_mass"] = self.elements.cumulative_mass[: n_el + 1]
        self.elements = K.Elements(**per_element)


def element_volumes(nodes, spherical):
    """Element volumes per unit area (planar) or per steradian (spherical)."""
    nodes = np.asarray(nodes, dtype=float)
    if spherical:
        return (nodes[1:] ** 3 - nodes[:-1] ** 3) / 3.0
    return np.diff(nodes)


def _lumped_node_masses(nodes, density, spherical):
    """Dual-cell lumping: each element gives each of its nodes the mass between the node and its midpoint."""
    vol = element_volumes(nodes, spherical)
    mass = density * vol
    mid = 0.5 * (nodes[1:] + nodes[:-1])
    left_part = density * element_volumes(np.column_stack([nodes[:-1], mid]).ravel(), spherical)[::2]
    node_mass = np.zeros(nodes.size)
    node_mass[:-1] += left_part
    node_mass[1:] += mass - left_part
    return vol, mass, node_mass


def _checked_nodes(body):
    nodes = np.asarray(body.nodes, dtype=float)
    if nodes.ndim != 1 or nodes.size < 3 or np.any(np.diff(nodes) <= 0.0):
        raise ValueError(f"body {body.name!r}: nodes must be strictly increasing with at least 2 elements")
    return nodes


def build_mesh(bodies, spherical):
    """Lay out the kernel state for ``bodies`` (ordered outward); returns a :class:`Mesh`."""
    parts = {key: [] for key in ("x", "v", "mass", "fixed", "left", "mat", "el_mass", "vol0", "energy", "p_gas",
                                 "sig")}
    first_el, last_el = [], []
    node_offset = el_offset = 0
    for b, body in enumerate(bodies):
        nodes = _checked_nodes(body)
        n_el = nodes.size - 1
        vol, mass, node_mass = _lumped_node_masses(nodes, body.density, spherical)
        node_fixed = np.zeros(nodes.size, dtype=np.int64)
        node_fixed[0] = 1 if body.fixed_first_node else 0
        node_fixed[-1] = 1 if body.fixed_last_node else 0
        p_gas, sig = 0.0, 0.0
        if isinstance(body.material, GasParameters):
            # uniform initial state: p = (γ-1) ρ E (Eq. 5.1), stress -(p - p_a)
            p_gas = gas_pressure(body.density, body.specific_energy, body.material.gamma)
            sig = -(p_gas - body.material.ambient_pressure)
        for key, value in (("x", nodes), ("v", np.broadcast_to(np.asarray(body.velocity, dtype=float), nodes.shape)),
                           ("mass", node_mass), ("fixed", node_fixed), ("left", np.arange(n_el) + node_offset),
                           ("mat", np.full(n_el, b, dtype=np.int64)), ("el_mass", mass), ("vol0", vol),
                           ("energy", np.full(n_el, body.specific_energy)), ("p_gas", np.full(n_el, p_gas)),
                           ("sig", np.full(n_el, sig))):
            parts[key].append(value)
        first_el.append(el_offset)
        last_el.append(el_offset + n_el - 1)
        node_offset += nodes.size
        el_offset += n_el
    joined = {key: np.concatenate(value) for key, value in parts.items()}
    if spherical and joined["x"][0] < 0.0:
        raise ValueError("spherical meshes need r >= 0")
    return Mesh(spherical=spherical, descriptions=list(bodies),
                materials=np.vstack([material_row(body.material, body.viscosity) for body in bodies]),
                nodes=_initial_nodes(joined), elements=_initial_elements(joined),
                bodies=K.Bodies(np.asarray(first_el, dtype=np.int64), np.asarray(last_el, dtype=np.int64)))


def _initial_nodes(joined):
    mass = joined["mass"]
    return K.Nodes(x=joined["x"], v=joined["v"].copy(), mass=mass, fixed=joined["fixed"], force=np.zeros(mass.size),
                   inv_mass=1.0 / mass)


def _initial_elements(joined):
    n_el = joined["el_mass"].size
    el_mass = joined["el_mass"]
    zeros = lambda: np.zeros(n_el)  # noqa: E731
    return K.Elements(
        left=joined["left"].astype(np.int64), mat=joined["mat"], mass=el_mass, vol0=joined["vol0"],
        vol=joined["vol0"].copy(), energy=joined["energy"], p_gas=joined["p_gas"], sig_r=joined["sig"].copy(),
        sig_t=joined["sig"].copy(), q=zeros(), sig_consolidation_r=zeros(), sig_consolidation_t=zeros(),
        sig_dynamic_r=zeros(), sig_dynamic_t=zeros(), mu=zeros(), dt=np.full(n_el, 1e300),
        origin=np.arange(n_el + 1, dtype=np.int64),  # first original element of each element
        # mass of all elements before each element (Lagrangian; gauges use it for exact mass fluxes)
        cumulative_mass=np.concatenate([[0.0], np.cumsum(el_mass)]),
    )


build_problem = build_mesh
"""Former name of :func:`build_mesh`."""


def initial_stable_step(mesh):
    """A safe first step from the acoustic/elastic wave speeds of the initial state."""
    nodes = mesh.nodes.x
    left = mesh.elements.left
    thickness = nodes[left + 1] - nodes[left]
    c2 = np.zeros(mesh.n_elements)
    for b, body in enumerate(mesh.descriptions):
        sl = mesh.body_elements(b)
        if isinstance(body.material, GasParameters):
            c2[sl] = gas_sound_speed_squared(body.specific_energy, body.material.gamma)
        else:
            c2[sl] = body.material.kappa / max(body.density, 1e-30)
    speed = np.sqrt(c2) + np.abs(np.diff(mesh.nodes.v)[left]) + 1e-300
    return float(np.min(thickness / speed))


MESH_BYTES_PER_ELEMENT = 8 * 64
"""Memory per element of a mesh [bytes], with a margin: building one peaks at about 47 8-byte words
per element (18 element and 6 node arrays plus the per-body parts :func:`build_mesh` joins), a run
holds about 41 (the mesh and the kernel's scratch arrays)."""


def mesh_bytes(n_elements, n_bodies=1):
    """Estimated peak memory of building and running a mesh of ``n_elements`` elements [bytes]."""
    return int(MESH_BYTES_PER_ELEMENT * (n_elements + n_bodies))
