"""The Newmark transitions of the reduced gangway, per configuration, shared between simulators.

Each plane's modal system (:class:`PlaneSystem`) has one Newmark-beta transition z <- A z + B s
(thesis App. B.4; :class:`g25_dynamics.newmark.Newmark`) per configuration: grid length,
telescope speed level and wind damping level. A transition is factorized once, on first use
or ahead of time by :func:`prepare_transitions`, and filed in a slot that every
:class:`~g25_dynamics.simulator.Simulator` of the same parameters and configuration reads.

The length grid and the prepared transitions (seconds of work) are also kept on disk
(:func:`disk_cached`), keyed by the parameters, the configuration and this package's source,
so that a node restarted with the same ones is ready at once.
"""
import functools
import hashlib
import math
import os
from pathlib import Path
import pickle

import numpy as np

from g25_dynamics import beam, kernel, reduction
from g25_dynamics.newmark import Newmark


SOURCE_DIGEST = hashlib.sha256(b''.join(
    path.read_bytes() for path in sorted(Path(__file__).parent.glob('*.py')))).hexdigest()
"""Digest of this package's source: a cached result of other code is never used."""


def cache_dir():
    """Folder of the disk cache: ``$G25_CACHE_DIR``, else ``$XDG_CACHE_HOME/g25_monitor``
    (``~/.cache/g25_monitor``)."""
    if os.environ.get('G25_CACHE_DIR'):
        return Path(os.environ['G25_CACHE_DIR'])
    return Path(os.environ.get('XDG_CACHE_HOME') or Path.home() / '.cache') / 'g25_monitor'


def disk_cached(name, key, build):
    """``build()``, or its result saved by an earlier call with the same ``name`` and ``key``
    (a repr of immutable values) and the same source. A cache that cannot be read is built
    again; one that cannot be written is only not kept (the result is the same)."""
    digest = hashlib.sha256(repr((key, SOURCE_DIGEST)).encode()).hexdigest()[:32]
    path = cache_dir() / f'{name}-{digest}.pickle'
    try:
        with open(path, 'rb') as f:
            return pickle.load(f)
    except (OSError, EOFError, pickle.UnpicklingError, AttributeError, ValueError):
        pass
    value = build()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f'.{os.getpid()}.partial')
        with open(partial, 'wb') as f:
            pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(partial, path)  # whole or absent, also with two processes at once
    except OSError:
        pass
    return value


@functools.lru_cache(maxsize=8)
def length_grid(params, spacing, n_vertical, n_horizontal):
    """:func:`reduction.build_length_grid`, cached in memory and on disk (parameters are
    immutable)."""
    return disk_cached('grid', (params, spacing, n_vertical, n_horizontal),
                       lambda: reduction.build_length_grid(params, spacing, n_vertical,
                                                           n_horizontal))


@functools.lru_cache(maxsize=8)
def grid_tables(params, spacing, n_vertical, n_horizontal):
    """Per-plane tables of :func:`length_grid` as stacked arrays for the compiled loop."""
    grid = length_grid(params, spacing, n_vertical, n_horizontal)
    def stack(planes, up, down):
        empty = np.zeros((0,) + planes[0].outputs.shape[1:] * 2)
        nodes = max(p.node_velocity.shape[0] for p in planes)
        velocity = np.zeros((len(planes), nodes, planes[0].omega.size))
        wind = np.zeros((len(planes), planes[0].omega.size, nodes))
        position = np.zeros((len(planes), nodes))
        for i, p in enumerate(planes):
            velocity[i, :p.node_velocity.shape[0]] = p.node_velocity
            wind[i, :, :p.node_wind.shape[1]] = p.node_wind
            position[i, :p.node_velocity.shape[0]] = p.model.mesh.nodes
        return (np.stack([p.outputs for p in planes]), np.stack([p.residual for p in planes]),
                np.stack(up) if up else empty, np.stack(down) if down else empty,
                np.stack([p.static_outputs[:, 0] for p in planes]), velocity, wind, position)
    return (stack(grid.vertical, grid.vertical_up, grid.vertical_down),
            stack(grid.horizontal, grid.horizontal_up, grid.horizontal_down))


class PlaneSystem:
    """Modal system of one plane: its matrices per configuration and the transition slots.

    Kinematic drive: q̈ + (η Ω² + 2 U G + c_a D) q̇ + (Ω² + U² H) q = Φᵀ f s - U̇ G q, with the
    transport matrices G, H of :func:`g25_dynamics.reduction.transport_matrices` at the
    telescope speed U; the winch's acceleration U̇ enters as a load on the state of the step
    before (load columns ``-G`` times U̇ q, after the load shapes and the drive torque).
    Torque drive: the rigid rotation is one more coordinate, coupled to the modes through the
    rotation load (App. B.2, eq. B.3, 4.30, 4.33); the drive torque acts on it, and so do the
    deck's angular acceleration (the drive turns the boom relative to the deck: the whole
    rotating inertia follows the deck's), the Coriolis load of the T-boom (its moment
    ∫ ρA_T y dy, which keeps the angular momentum as the inertia grows) and the moments of the
    transport loads.
    """

    def __init__(self, planes, config, eta, base_inertia, sign, torque_driven, speed_levels,
                 wind_levels, modal_forces=False):
        self.planes, self.config = planes, config
        self.eta, self.base_inertia, self.sign = eta, base_inertia, sign
        self.torque_driven, self.modal_forces = torque_driven, modal_forces
        modes = planes[0].omega.size
        n = modes + (1 if torque_driven else 0)
        k = planes[0].modal_loads.shape[1] + (1 if torque_driven else 0) + modes + \
            (modes if modal_forces else 0)
        self.size = n
        self.slot = np.full((len(planes), speed_levels, wind_levels), -1, dtype=np.int64)
        self.A = np.zeros((16, 3 * n, 3 * n))
        self.B = np.zeros((16, 3 * n, k))
        self.decoupled = np.zeros(16, dtype=np.bool_)
        self.count = 0

    def matrices(self, index, speed, aero):
        """Modal M, C, K and load map at grid ``index``, telescope speed, wind damping."""
        r = self.planes[index]
        n = r.omega.size
        gradient = r.transport_gradient
        C = np.diag(self.eta * r.omega**2) + 2 * speed * gradient + aero * r.aero_damping
        K = np.diag(r.omega**2) + speed**2 * r.transport_curvature
        if not self.torque_driven:
            return np.eye(n), C, K, np.hstack([r.modal_loads, -gradient])
        k = r.modal_loads.shape[1]
        M = np.eye(n + 1)
        M[0, 0] = self.base_inertia + r.rotation_inertia
        M[0, 1:] = M[1:, 0] = -self.sign * r.modal_loads[:, 1]
        C_aug, K_aug = np.zeros((n + 1, n + 1)), np.zeros((n + 1, n + 1))
        C_aug[1:, 1:], K_aug[1:, 1:] = C, K
        C_aug[0, 1:] = -self.sign * 2 * speed * r.moment_gradient
        K_aug[0, 1:] = -self.sign * speed**2 * r.moment_curvature
        load_map = np.zeros((n + 1, k + 1 + n))
        load_map[1:, :k] = r.modal_loads
        load_map[0, 1] = -self.sign * M[0, 0]  # the deck's angular acceleration
        load_map[0, k - 1] = -self.sign * r.tee_moment  # the Coriolis load's moment
        load_map[0, k] = 1.0  # the drive torque acts on the rigid rotation
        load_map[1:, k + 1:] = -gradient
        load_map[0, k + 1:] = self.sign * r.moment_gradient
        return M, C_aug, K_aug, load_map

    def add_transition(self, index, speed_level, wind_level, aero_per_level):
        """Factorize the configuration once and file its transition in a new slot."""
        cfg = self.config
        M, C, K, load_map = self.matrices(index, speed_level * cfg.speed_resolution_m_s,
                                          wind_level * aero_per_level)
        if self.modal_forces:  # modal forces on the elastic coordinates, after the loads
            elastic = np.zeros((self.size, self.planes[index].omega.size))
            elastic[self.size - elastic.shape[1]:] = np.eye(elastic.shape[1])
            load_map = np.hstack([load_map, elastic])
        A, B = Newmark(M, C, K, cfg.time_step_s, cfg.beta, cfg.gamma).transition()
        if self.count == self.A.shape[0]:  # grow by doubling: amortized O(1) per slot
            self.A = np.concatenate([self.A, np.zeros_like(self.A)])
            self.B = np.concatenate([self.B, np.zeros_like(self.B)])
            self.decoupled = np.concatenate([self.decoupled, np.zeros_like(self.decoupled)])
        self.A[self.count], self.B[self.count] = A, B @ load_map
        self.decoupled[self.count] = decoupled(A)
        speed_mid = (self.slot.shape[1] - 1) // 2
        self.slot[index, speed_level + speed_mid, wind_level] = self.count
        self.count += 1

    def static_state(self, index, loads, angle):
        """State [x, ẋ, ẍ] of static equilibrium under ``loads`` (the first columns of the
        load map; rigid angle ``angle``)."""
        M, C, K, load_map = self.matrices(index, 0.0, 0.0)
        x = np.zeros(self.size)
        elastic = slice(1, None) if self.torque_driven else slice(None)
        force = load_map[:, :len(loads)] @ loads
        x[elastic] = np.linalg.solve(K[elastic, elastic], force[elastic])
        if self.torque_driven:
            x[0] = angle
        return np.concatenate([x, np.zeros(2 * self.size)])


@functools.lru_cache(maxsize=8)
def plane_systems(params, config):
    """The two plane systems of a configuration, shared by its Simulators.

    They hold only transitions filed on first use, never a state, so every Simulator of the
    same parameters and configuration can reuse the factorizations of the others.
    """
    grid = length_grid(params, config.length_spacing_m, config.vertical_modes,
                       config.horizontal_modes)
    b = params.base
    eta = params.damping.kelvin_voigt_eta_s
    wind_levels = int(round(config.max_wind_m_s / config.wind_resolution_m_s)) + 1
    speed_levels = 2 * int(math.ceil(params.extension.telescope_speed_m_s
                                     / config.speed_resolution_m_s)) + 1
    return (PlaneSystem(grid.vertical, config, eta, b.luff_inertia_kg_m2, -1.0,
                         config.luff_drive == 'torque', speed_levels, 1),
            PlaneSystem(grid.horizontal, config, eta, b.slew_inertia_kg_m2, 1.0,
                         config.slew_drive == 'torque', speed_levels, wind_levels,
                         config.wind_drag == 'quadratic'))


def prepare_transitions(params, config):
    """Factorize every telescope-speed configuration of every grid length, in calm air.

    A live node calls this at start so that no deck-sample callback waits for a first-use
    factorization while the telescope ramps up or down; wind speeds are still met on use.
    The result is kept on disk (:func:`disk_cached`): a restart takes it from there.
    """
    vertical, horizontal = plane_systems(params, config)

    def factorize():
        mid = (vertical.slot.shape[1] - 1) // 2
        for plane in (vertical, horizontal):
            for index in range(len(plane.planes)):
                for level in range(-mid, mid + 1):
                    if plane.slot[index, level + mid, 0] < 0:
                        plane.add_transition(index, level, 0, 0.0)  # wind level 0: none
        return [(p.slot.copy(), p.A[:p.count].copy(), p.B[:p.count].copy())
                for p in (vertical, horizontal)]
    if vertical.count or horizontal.count:  # filed in this process already: just complete
        factorize()
        return
    for plane, (slot, A, B) in zip((vertical, horizontal),
                                   disk_cached('transitions', (params, config), factorize)):
        if plane.count == 0:
            plane.slot[:], plane.count = slot, A.shape[0]
            plane.A, plane.B = A, B
            plane.decoupled = np.array([decoupled(a) for a in A], dtype=np.bool_)


@functools.lru_cache(maxsize=8)
def drive_tables(params, spacing, n_vertical, n_horizontal):
    """Per plane of :func:`length_grid`, per grid point: the drive's inertia (kg m^2, the
    base's plus the boom's rotation inertia) and the dead-weight moment table of
    :class:`g25_dynamics.kernel.PlaneTables` (the boom's weight moment per unit gravity,
    kg m, then its mass centre's displacement per modal coordinate); shared by every
    Simulator of the grid, as a record's start builds one."""
    grid = length_grid(params, spacing, n_vertical, n_horizontal)
    b = params.base
    inertia = (np.array([b.luff_inertia_kg_m2 + p.rotation_inertia for p in grid.vertical]),
               np.array([b.slew_inertia_kg_m2 + p.rotation_inertia for p in grid.horizontal]))
    weight_moment = tuple(np.array([np.concatenate([[beam.dead_weight_moment(
        p.model.mesh, 1.0)], p.modal_loads[:, 0]]) for p in planes])
        for planes in (grid.vertical, grid.horizontal))
    return inertia, weight_moment


def plane_tables(system, grid_tables, inertia, weight_moment):
    """The :class:`g25_dynamics.kernel.PlaneTables` of a plane: its grid tables, the drive
    inertia (kg m^2) and dead-weight moment per unit gravity (kg m) per grid point and the
    transitions filed so far."""
    return kernel.PlaneTables(*grid_tables, inertia, weight_moment, system.slot, system.A,
                              system.B, system.decoupled)


def decoupled(A):
    """Whether the displacement rows of a Newmark transition ``A`` (3n, 3n) couple each
    coordinate with itself only: their blocks on x, ẋ and ẍ are diagonal (classical modes
    with no transport, aerodynamic or rigid-rotation coupling), so that a step takes three
    products per row (:func:`g25_dynamics.kernel._newmark_step`)."""
    n = A.shape[0] // 3
    blocks = A[:n].reshape(n, 3, n).transpose(1, 0, 2)  # (x/ẋ/ẍ, row, column)
    return bool(np.all(blocks[:, ~np.eye(n, dtype=bool)] == 0.0))

