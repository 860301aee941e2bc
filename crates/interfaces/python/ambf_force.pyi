"""ambf_force: rigid-body dynamics and force control of AMBF robots (da Vinci MTM, PSM,
ECM; KUKA LBR), at native speed.

Conventions
-----------
- Units: SI — m, kg, s, rad, N, N·m.
- Joint arrays (q, qd, qdd, tau, limits, gains) are float64 of length ``nv`` in *model
  order* (``Model.joint_names``); ``Model.to_ambf_order`` / ``from_ambf_order`` convert to
  and from AMBF's active-joint order (what AMBF publishes and accepts).
- q has AMBF's sign and zero (Bullet's hinge angle / slider position).
- Placements are 4×4 homogeneous transforms ``world ← frame``.
- Spatial vectors are ``[linear; angular]``: twists ``[v; ω]``, wrenches ``[f; n]``;
  Jacobians are 6 × nv with rows (linear xyz, angular xyz).
- Reference frames for Jacobians: ``"local"`` (the frame's own axes, velocity of its
  origin), ``"world"`` (spatial velocity at the world origin, world axes),
  ``"local_world_aligned"`` (velocity of the frame origin in world axes).
- Errors: ``TypeError`` for a wrong type or dtype, ``ValueError`` for a wrong shape,
  NaN/inf or an unknown name; ``FileNotFoundError`` for a missing model file.
- Inputs may be float64 arrays (any stride) or sequences of floats; inputs are copied
  first, so ``out=`` may alias an input. ``out=`` must be a C-contiguous, writable float64
  array of the result's shape; it is returned.
"""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float]]
Vec = npt.NDArray[np.float64]
Mat = npt.NDArray[np.float64]
Frame = Literal["local", "world", "local_world_aligned"]
Body = Union[str, int]
"""An ADF body name (its mesh frame: what AMBF publishes as the body pose), a link name
(the link/joint frame), or a link index (0 = world)."""

class LoopInfo(TypedDict):
    name: str
    kind: Literal["revolute", "prismatic", "fixed", "p2p"]
    parent_link: str
    child_link: str
    passive: bool

class Status(TypedDict):
    safe: Optional[Literal["non_finite_state", "outside_joint_limits", "non_finite_output"]]
    joint: Optional[int]
    saturated: bool

class ClosureReport(TypedDict):
    converged: bool
    iterations: int
    pivot_residual: float
    """Largest primary (pivot) residual (m) at the end."""
    secondary_residual: float
    """Largest secondary residual (m or rad) — what the file's geometry cannot close (the
    MTM's slightly inconsistent axes, a redundant p2p); NaN when not converged."""

class IkResult(TypedDict):
    q: Vec
    converged: bool
    iterations: int
    position_error: float
    orientation_error: float

class Model:
    """An AMBF robot as a spanning tree of 1-DOF joints (loops cut), with its own reusable
    workspace: the algorithm methods allocate nothing but their result arrays."""

    @staticmethod
    def from_adf(
        path: Union[str, PathLike[str]],
        gravity: Optional[ArrayLike] = None,
        inertia: Literal["ambf", "mesh"] = "ambf",
        params: Optional[Union[str, PathLike[str]]] = None,
    ) -> Model:
        """Loads an ADF (YAML) file. ``gravity``: (gx, gy, gz) in m/s² overriding the file's
        world/model/body gravity (the shipped files set zero). ``inertia``: ``"ambf"`` —
        AMBF's AABB-box estimate for bodies without an ``inertia`` key (what AMBF simulates)
        — or ``"mesh"`` — the volume inertia of the closed collision mesh. ``params``: a
        parameter file (``identify(..., out=...)``) whose link inertias replace the file's."""
    @staticmethod
    def from_urdf(
        path: Union[str, PathLike[str]],
        gravity: Optional[ArrayLike] = None,
    ) -> Model:
        """Loads a URDF file as a fixed-base model (root link welded to the world): revolute
        and continuous joints rotate (continuous: no limits), prismatic joints slide, fixed
        joints merge their child link into its parent; joint and link names are the file's.
        Units: m, kg, kg·m², rad. ``gravity``: (gx, gy, gz) in m/s², default (0, 0, −9.81).
        Raises ``FileNotFoundError`` for a missing file and ``ValueError`` (naming the file,
        line and link/joint) for a bad one; floating and planar joints are not supported."""
    @staticmethod
    def load(
        path: Union[str, PathLike[str]],
        gravity: Optional[ArrayLike] = None,
        inertia: Literal["ambf", "mesh"] = "ambf",
        params: Optional[Union[str, PathLike[str]]] = None,
    ) -> Model:
        """Loads a model file of either format, told by its extension (``.urdf``: URDF,
        anything else: ADF) — the loader the CLI and scenario files use. Arguments as
        ``from_adf``; ``inertia="mesh"`` on a URDF file raises ``ValueError``."""
    @property
    def nv(self) -> int:
        """Number of joint coordinates (moving links)."""
    @property
    def joint_names(self) -> list[str]:
        """Tree joints (AMBF names) in model order: the order of every joint array."""
    @property
    def joint_kinds(self) -> list[Literal["revolute", "prismatic"]]: ...
    @property
    def link_names(self) -> list[str]:
        """Link names, index 0 = "world"; link i is moved by joint i − 1."""
    @property
    def body_names(self) -> list[str]:
        """Every ADF body of the model (static ones included)."""
    @property
    def parents(self) -> list[int]:
        """Parent link of each link (entry 0: 0)."""
    @property
    def ambf_active_joints(self) -> list[str]:
        """AMBF's active joints of the root body, in AMBF's publish/command order (tree and
        loop-closure joints alike)."""
    @property
    def lower(self) -> Vec:
        """Lower joint limits (rad or m; −inf when none)."""
    @property
    def upper(self) -> Vec:
        """Upper joint limits (rad or m; +inf when none)."""
    @property
    def gravity_vector(self) -> Vec:
        """Gravity (m/s²), world frame."""
    @property
    def namespace(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def source_format(self) -> Literal["ADF", "URDF", "links"]:
        """The kind of file the model was built from."""
    @property
    def total_mass(self) -> float:
        """Mass (kg) of the moving links."""
    @property
    def loops(self) -> list[LoopInfo]:
        """Loop-closing joints (not in the tree dynamics)."""
    @property
    def warnings(self) -> list[str]: ...
    def joint_index(self, name: str) -> int:
        """Model-order index of a joint (AMBF name, name with spaces, or YAML id)."""
    def neutral(self) -> Vec:
        """q = 0 clamped into the limits."""
    def to_ambf_order(self, x: ArrayLike, fill: float = 0.0) -> Vec:
        """Model order (nv) → AMBF active order (len(ambf_active_joints)); active joints
        that are loop closures get ``fill``."""
    def from_ambf_order(self, x: ArrayLike, fill: float = 0.0) -> Vec:
        """AMBF active order → model order; tree joints AMBF does not list get ``fill``."""
    def inspect(self) -> str:
        """Bodies, inertias and their source, joints, loops, AMBF order, warnings."""
    def to_urdf(self, name: Optional[str] = None) -> str:
        """The spanning tree as URDF (one ``<body>__body`` frame per ADF body)."""
    def to_mjcf(self, name: Optional[str] = None) -> str:
        """The spanning tree as MuJoCo MJCF: nested bodies, hinge/slide joints along the
        link z axis, full inertias, gravity, 1 ms step, no contacts, one ``<body>__body``
        site per ADF body; loop closures as ``connect`` (p2p, revolute) / ``weld``
        (fixed) equalities."""

    # --- kinematics -----------------------------------------------------------------------
    def fk(self, q: ArrayLike, *, out: Optional[Mat] = None) -> Mat:
        """Link placements oMi, shape (nv + 1, 4, 4); entry 0 is the world."""
    def body_placement(self, q: ArrayLike, body: Body, point: Optional[ArrayLike] = None) -> Mat:
        """World placement (4×4) of a body's mesh frame / a link frame, optionally offset
        by ``point`` (m, in that frame)."""
    def body_placements(self, q: ArrayLike) -> dict[str, Mat]:
        """World placements (4×4) of every ADF body's mesh frame, by name."""
    def frame_jacobian(
        self,
        q: ArrayLike,
        body: Body,
        point: Optional[ArrayLike] = None,
        frame: Frame = "local",
        *,
        out: Optional[Mat] = None,
    ) -> Mat:
        """6 × nv Jacobian (rows: linear, angular) of the frame (offset by ``point``)."""
    def jdot_qd(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        body: Body,
        point: Optional[ArrayLike] = None,
        frame: Frame = "local",
    ) -> Vec:
        """J̇q̇ (6): the frame's acceleration at q̈ = 0 — spatial for "local"/"world",
        classical (origin acceleration, world axes) for "local_world_aligned"."""

    # --- dynamics -------------------------------------------------------------------------
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *, out: Optional[Vec] = None) -> Vec:
        """Inverse dynamics τ = M q̈ + C q̇ + g (N·m or N)."""
    def crba(self, q: ArrayLike, *, out: Optional[Mat] = None) -> Mat:
        """Joint-space inertia M(q), nv × nv, symmetric (kg·m², kg)."""
    def aba(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *, out: Optional[Vec] = None) -> Vec:
        """Forward dynamics q̈ = M⁻¹(τ − C q̇ − g)."""
    def joint_torque_regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *,
                               out: Optional[Mat] = None) -> Mat:
        """Y(q, q̇, q̈), nv × 10 nv: τ = Y π (π: ``parameters()``)."""
    def parameters(self) -> Vec:
        """π (10 nv): per link [m, m c, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz], I about the link origin."""
    def gravity(self, q: ArrayLike, *, out: Optional[Vec] = None) -> Vec:
        """Generalized gravity g(q): the effort that holds the robot at q."""
    def actuation_map(self, q: ArrayLike, *, out: Optional[Mat] = None) -> Mat:
        """B(q) (nv × nv): the generalized forces of effort commands u are B u. The identity
        except on AMBF's sliders (central forces at the two bodies' centres of mass)."""
    def commands_for(self, q: ArrayLike, tau: ArrayLike, *, out: Optional[Vec] = None) -> Vec:
        """The effort commands u = B(q)⁻¹ τ whose generalized forces are τ: what to send AMBF."""
    def nle(self, q: ArrayLike, qd: ArrayLike, *, out: Optional[Vec] = None) -> Vec:
        """Nonlinear effects h = C q̇ + g."""
    def coriolis(self, q: ArrayLike, qd: ArrayLike, *, out: Optional[Mat] = None) -> Mat:
        """A Coriolis matrix C (nv × nv): C q̇ = h − g, Ṁ = C + Cᵀ."""
    def task_space_inertia(
        self,
        q: ArrayLike,
        body: Body,
        point: Optional[ArrayLike] = None,
        frame: Frame = "local_world_aligned",
        damping: float = 0.0,
    ) -> Mat:
        """Operational-space inertia Λ = (J M⁻¹ Jᵀ)⁻¹ (6 × 6); ``damping`` > 0 regularizes."""
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float:
        """½ q̇ᵀ M q̇ (J)."""
    def potential_energy(self, q: ArrayLike) -> float:
        """Gravity potential (J), zero at the world origin."""

# --- trajectories -------------------------------------------------------------------------

class JointHold:
    """Hold a posture q (model order)."""
    def __init__(self, q: ArrayLike) -> None: ...
    def sample(self, t: float) -> tuple[Vec, Vec, Vec]:
        """(q, qd, qdd) at time t (s)."""
    @property
    def end_time(self) -> float: ...

class JointQuintic:
    """Rest-to-rest quintic from q0 at t0 to q1 at t0 + duration (s)."""
    def __init__(self, q0: ArrayLike, q1: ArrayLike, duration: float, t0: float = 0.0) -> None: ...
    def sample(self, t: float) -> tuple[Vec, Vec, Vec]: ...
    @property
    def end_time(self) -> float: ...

class CartesianHold:
    """Hold a tool pose (4×4, world)."""
    def __init__(self, pose: ArrayLike) -> None: ...
    def sample(self, t: float) -> tuple[Mat, Vec, Vec]:
        """(pose 4×4, velocity [v; ω], acceleration) at t, world axes."""

class CartesianLine:
    """The tool origin along a straight line from ``start``'s origin to ``end`` (m) at
    ``speed`` (m/s) from t0, orientation held."""
    def __init__(self, start: ArrayLike, end: ArrayLike, speed: float, t0: float = 0.0) -> None: ...
    def sample(self, t: float) -> tuple[Mat, Vec, Vec]: ...
    @property
    def end_time(self) -> float: ...

class MinimumJerk:
    """Minimum-jerk pose motion from ``start`` to ``end`` (4×4) over ``duration`` s."""
    def __init__(self, start: ArrayLike, end: ArrayLike, duration: float, t0: float = 0.0) -> None: ...
    def sample(self, t: float) -> tuple[Mat, Vec, Vec]: ...
    @property
    def end_time(self) -> float: ...

JointTarget = Union[JointHold, JointQuintic, ArrayLike]
CartesianTarget = Union[CartesianHold, CartesianLine, MinimumJerk, ArrayLike]
Gains = Union[float, ArrayLike]

# --- controllers ---------------------------------------------------------------------------

class _Controller:
    def update(
        self,
        q: ArrayLike,
        qd: ArrayLike,
        t: float,
        wrench: Optional[ArrayLike] = None,
        *,
        out: Optional[Vec] = None,
    ) -> Vec:
        """Joint efforts τ (N·m or N, model order) for the measured q (rad or m), qd, time
        t (s) and optionally the measured tool wrench [f; n] (N, N·m; world axes, at the
        tool origin). A non-finite or out-of-limits state gives the safe output (g(q), or
        zero when q is not finite), flagged in ``status``; efforts are clamped to
        ``effort_limit``."""
    @property
    def status(self) -> Status: ...
    effort_limit: Vec
    """|τ_i| ≤ effort_limit[i] (inf: none); a scalar sets all joints."""
    limit_margin: float
    """How far (rad or m) beyond a joint limit before the safe output is used."""
    @property
    def name(self) -> str: ...

Loops = Literal["cut", "closed"]
"""How a law treats a model's kinematic loops. ``"cut"`` (default): the spanning tree, every
joint a coordinate and driven. ``"closed"``: the law in the actuated coordinates of the
closed-loop mechanism (the full MTM, PSM, ECM): each update closes the loops from the
measured actuated joints (the passive entries of q are only the closure's starting guess;
AMBF does not publish them), uses the constrained dynamics (M_a = GᵀMG, h_a, g_a = Gᵀg,
J_a = JG; Featherstone 2008 §8.3) and returns the actuated efforts in model order with zero
on the passive joints. Gains, targets and postures stay per joint in model order; their
passive entries are ignored. Construction raises ValueError if the loops do not close at
q = 0; on a model without loops ``"closed"`` equals the tree law."""

class _LoopsLaw:
    """The ``loops=`` keyword's properties (mixed into the controllers that take it)."""
    @property
    def loops(self) -> Loops: ...
    @property
    def actuated_indices(self) -> list[int]:
        """Model-order indices of the joints that receive efforts (all with "cut")."""
    @property
    def actuated(self) -> list[str]:
        """Names of the joints that receive efforts."""

class BulletPlant:
    """AMBF 2.0's own step restated: the model's robot file as AMBF's Bullet world holds it
    (a rigid body per ADF body, a constraint per joint, the sequential-impulse solver with
    solver_iterations iterations, AMBF's default 10), stepped at 1 ms and driven as AMBF is in
    lock-step: step(tau) sends efforts (model order) that act from the next step; q and qd are
    what AMBF publishes (float32, qd its backward difference). Starts at the file's pose."""
    def __init__(self, model: Model, *, solver_iterations: int = 10) -> None: ...
    def step(self, tau: ArrayLike) -> None: ...
    def hold(self, tau: ArrayLike) -> None: ...
    @property
    def q(self) -> npt.NDArray[np.float64]: ...
    @property
    def qd(self) -> npt.NDArray[np.float64]: ...
    @property
    def t(self) -> float: ...

class GravityCompensation(_Controller, _LoopsLaw):
    """τ = g(q) + viscous·q̇ + coulomb·tanh(q̇/epsilon); loops="closed": u = Gᵀ g(q) (+
    friction) on the actuated joints, zero on the passive ones. ambf_solver_iterations=N:
    instead of g(q), the efforts that hold the arm still in AMBF's Bullet world with N solver
    iterations per step (AMBF's default 10)."""
    def __init__(
        self,
        model: Model,
        viscous: Optional[Gains] = None,
        coulomb: Optional[Gains] = None,
        epsilon: float = 0.01,
        *,
        loops: Loops = "cut",
        ambf_solver_iterations: Optional[int] = None,
    ) -> None: ...

class ClosedGravityCompensation(_Controller):
    """Gravity compensation of a closed-loop mechanism: closes the loops from the measured q
    (actuated entries measured, passive ones the closure's starting guess) and returns
    u = Gᵀ g(q) on the actuated joints, zero on the passive ones (model order, N·m or N). If
    the loops cannot be closed the safe output is returned (status "non_finite_output")."""
    def __init__(self, model: Model) -> None: ...
    @property
    def actuated(self) -> list[str]: ...
    @property
    def actuated_indices(self) -> list[int]: ...

class JointPd(_Controller, _LoopsLaw):
    """τ = kp (q_d − q) + kd (q̇_d − q̇) + g(q); kp in N·m/rad (N/m), kd in N·m·s/rad;
    loops="closed": τ_a = kp (q_d,a − q_a) + kd (q̇_d,a − q̇_a) + Gᵀ g(q)."""
    def __init__(
        self, model: Model, target: JointTarget, kp: Gains, kd: Gains, *, loops: Loops = "cut"
    ) -> None: ...
    @property
    def kp(self) -> Vec: ...
    @property
    def kd(self) -> Vec: ...
    def set_gains(self, kp: Gains, kd: Gains) -> None: ...
    def set_target(self, target: JointTarget) -> None: ...
    def target(self, t: float) -> tuple[Vec, Vec, Vec]: ...

class JointImpedance(_Controller, _LoopsLaw):
    """τ = K (q_d − q) + D (q̇_d − q̇) + RNEA(q, q̇, q̈_d); loops="closed": the feed-forward
    is the closed inverse dynamics M_a q̈_d,a + h_a."""
    def __init__(
        self,
        model: Model,
        target: JointTarget,
        stiffness: Gains,
        damping: Gains,
        *,
        loops: Loops = "cut",
    ) -> None: ...
    @property
    def stiffness(self) -> Vec: ...
    @property
    def damping(self) -> Vec: ...
    def set_gains(self, stiffness: Gains, damping: Gains) -> None: ...
    def set_target(self, target: JointTarget) -> None: ...
    def target(self, t: float) -> tuple[Vec, Vec, Vec]: ...

class ComputedTorque(_Controller, _LoopsLaw):
    """τ = M (q̈_d + kd ė + kp e) + C q̇ + g; kp in 1/s², kd in 1/s; loops="closed":
    τ_a = M_a (q̈_d,a + kd ė_a + kp e_a) + h_a (actuated error: ë + kd ė + kp e = 0)."""
    def __init__(
        self, model: Model, target: JointTarget, kp: Gains, kd: Gains, *, loops: Loops = "cut"
    ) -> None: ...
    @property
    def kp(self) -> Vec: ...
    @property
    def kd(self) -> Vec: ...
    def set_gains(self, kp: Gains, kd: Gains) -> None: ...
    def set_target(self, target: JointTarget) -> None: ...
    def target(self, t: float) -> tuple[Vec, Vec, Vec]: ...

class CartesianImpedance(_Controller, _LoopsLaw):
    """Target dynamics M_d ë + D_d ė + K_d e = F_ext of a tool frame (world axes, tool
    origin). stiffness K_d (N/m ×3, N·m/rad ×3); damping D_d or None (from
    ``damping_ratio``); inertia M_d (kg ×3, kg·m² ×3) or None (M_d = Λ, no sensor needed).
    loops="closed": every term in actuated coordinates (J_a = JG, Λ_a = (J_a M_a⁻¹ J_aᵀ)⁻¹,
    τ_a = J_aᵀ F + h_a, posture projected by N_aᵀ); the tool may be on a loop link."""
    def __init__(
        self,
        model: Model,
        body: Body,
        target: CartesianTarget,
        stiffness: Union[float, ArrayLike],
        *,
        point: Optional[ArrayLike] = None,
        mode: Literal["pose", "position"] = "pose",
        damping: Optional[ArrayLike] = None,
        damping_ratio: float = 1.0,
        inertia: Optional[ArrayLike] = None,
        compensate_coriolis: bool = True,
        singularity_damping: float = 1e-3,
        posture: Optional[ArrayLike] = None,
        posture_stiffness: Optional[Gains] = None,
        posture_damping: Optional[Gains] = None,
        loops: Loops = "cut",
    ) -> None: ...
    stiffness: Vec
    damping: Optional[Vec]
    damping_ratio: float
    inertia: Optional[Vec]
    posture: Optional[Vec]
    def set_posture_gains(self, stiffness: Gains, damping: Gains) -> None: ...
    def set_target(self, target: CartesianTarget) -> None: ...
    def target(self, t: float) -> tuple[Mat, Vec, Vec]: ...
    @property
    def tool(self) -> tuple[int, Mat]:
        """(link index, 4×4 placement of the tool in the link frame)."""
    @property
    def last_force(self) -> Vec:
        """Task wrench F of the last update (world axes, tool origin)."""
    @property
    def last_error(self) -> Vec:
        """Pose error e = x − x_0 (m, rad) of the last update."""

class ScenarioSteady(TypedDict):
    disturbance: int
    axis: Literal["x", "y", "z"]
    force: float
    stiffness: float
    predicted: float
    measured: float
    error_percent: float

def run_scenario(
    path: str,
    overrides: Optional[Dict[str, Any]] = None,
    *,
    duration: Optional[float] = None,
    out: Optional[str] = None,
) -> Dict[str, Any]:
    """Runs a scenario file (as `ambf-force run`) and returns a dict: ``name``, ``summary``
    (drift and tracking errors in rad/m, forces in N, ``steady``: the steady-state checks of
    force windows, safe/saturated step counts), ``columns`` (log header), ``log`` (float64
    array, one row per step: t in s, then the columns), ``elapsed_s`` and ``files`` (written
    to ``out`` when given: log.csv, summary.txt, plots). ``overrides`` replaces keys as
    ``--sweep key=value`` does. ValueError names the file, line and key of a bad file.

    The summary's latency entries: ``latency_steps`` (the plant's), ``latency_compensation``
    (what wrapped the law, or None), ``latency_margin`` (the uncompensated law's margin at
    the initial state) and ``latency_margin_final`` (at the last logged state, with its
    ``t``), each a :class:`LatencyMarginInfo` or None."""

def run_teleoperation(
    path: str,
    overrides: Optional[Dict[str, Any]] = None,
    *,
    duration: Optional[float] = None,
    out: Optional[str] = None,
) -> Dict[str, Any]:
    """Runs a teleoperation scenario file (two robots: a master driving a slave, see
    docs/teleoperation.md) as ``ambf-force run`` does, and returns a dict: ``name``,
    ``summary`` (``tracking_rms``/``tracking_max``/``slave_travel`` in m, ``contact_force``
    and ``felt_force`` in N and their ``force_ratio`` (felt / (force scale x contact), None
    out of contact), ``estimated_force`` (N, the wrench estimated from the slave's efforts
    with ``teleoperation.environment_wrench: estimated``, else None), ``worst_net_output``
    and ``exchanged`` in J, ``late_swing`` in m, ``dissipated`` (J the tanks discarded above
    their caps), ``withheld`` (J of predicted work the passivity controllers held back),
    ``setup``, ``text``),
    ``columns`` and ``pair`` (float64 array: t, the tracking error, felt, contact and
    estimated force in the camera frame, commanded forces, port energies, tank levels), ``master`` and ``slave`` (each ``columns`` and ``log``),
    ``elapsed_s`` and ``files`` (with ``out``). ValueError names the file, line and key of a
    bad file."""

def identify(
    model: Model,
    logs: Sequence[str],
    *,
    loops: str = "closed",
    friction: str = "none",
    method: str = "ols",
    cutoff: Optional[float] = None,
    effort_delay: int = 1,
    trim: int = 0,
    body_damping: bool = True,
    holdout: Optional[str] = None,
    out: Optional[str] = None,
) -> Dict[str, Any]:
    """Base parameters from motion logs, as ``ambf-force identify`` (docs/identification.md;
    ``method``: "ols", "wls" or "consistent", every link kept a rigid body):
    ``samples``, ``joints``, ``condition``, ``residual_rms``, ``joint_residual_rms``,
    ``joint_effort_rms``, ``file_joint_residual_rms``, ``joint_sigma``, ``base_parameters``
    (dicts: ``combination``, ``value``, ``std``, ``file``), ``theta``, ``inconsistent_links``,
    and ``holdout`` (per joint ``effort_rms``, ``error_rms``) when a held-out log is given.
    ``out`` writes the parameter file."""

def excite(
    model: Model,
    *,
    loops: str = "closed",
    base_hz: float = 0.2,
    harmonics: int = 5,
    periods: float = 2.0,
    margin: float = 0.1,
    max_velocity: float = 1.5,
    iterations: int = 300,
    seed: int = 1,
    friction: str = "none",
    out: Optional[str] = None,
) -> Dict[str, Any]:
    """An excitation as ``ambf-force excite``: ``scenario`` (YAML text, written to ``out``),
    ``condition``, ``initial_condition``, ``base``, ``joints``, ``q0``, ``a``, ``b``."""

class CriticalModeInfo(TypedDict):
    label: str
    latency_steps: int
    modulus: float
    frequency_hz: float
    translation: float
    rotation: float
    null_space: float
    dominant_joint: str
    dominant_share: float

class LatencyMarginInfo(TypedDict, total=False):
    max_stable: Optional[int]
    capped: bool
    spectral_radius: List[float]
    text: str
    critical: CriticalModeInfo
    t: float

def solve_ik(
    model: Model,
    body: Body,
    target: ArrayLike,
    q0: ArrayLike,
    *,
    point: Optional[ArrayLike] = None,
    mode: Literal["pose", "position"] = "pose",
    max_iterations: int = 500,
    tolerance: float = 1e-9,
    posture: Optional[ArrayLike] = None,
) -> IkResult:
    """Damped-least-squares IK of a frame to a 4×4 target within the joint limits."""

# --- closed loops (actuated coordinates) ---------------------------------------------------

class ClosedLoops:
    """The closed-loop view of a model with loop closures (the full MTM, PSM, ECM): the
    closures are constraints φ(q) = 0 on the tree coordinates; the actuated coordinates q_a
    are independent, the passive ones q_p are solved from them. Owns a reusable workspace:
    the methods allocate nothing but their result arrays.

    ``q`` is always the full tree configuration (model order, length ``nv``, rad or m), a
    closed one (from ``close``; elsewhere the results are those of the linearisation at q).
    Actuated arrays (``qd_a``, ``qdd_a``, ``tau_a`` and the results) have length ``na``, in
    the order of ``actuated``. ``q`` is an array or sequence (as for ``Model``), not a dict.

    ``actuated``: joint names or model-order indices (default: the ADF's non-passive tree
    joints); every passive joint must be constrained by a closure (ValueError otherwise). A
    model without loops is accepted with every joint actuated: the methods then reduce to the
    tree algorithms (G = identity, no constraint rows, rank 0)."""
    def __init__(self, model: Model, actuated: Optional[Sequence[Union[str, int]]] = None) -> None: ...
    @property
    def model(self) -> Model: ...
    @property
    def nv(self) -> int:
        """Number of tree coordinates (length of q)."""
    @property
    def na(self) -> int:
        """Number of actuated coordinates."""
    @property
    def actuated(self) -> list[str]:
        """Actuated joint names, in the order of every actuated array."""
    @property
    def actuated_indices(self) -> list[int]:
        """Model-order indices of the actuated joints: q[actuated_indices] is q_a."""
    @property
    def passive(self) -> list[str]:
        """Passive joint names (solved by the closure; no effort)."""
    @property
    def passive_indices(self) -> list[int]: ...
    @property
    def loops(self) -> list[str]:
        """Names of the loop-closing joints."""
    @property
    def rows(self) -> tuple[int, int]:
        """(primary, secondary) number of constraint rows."""
    @property
    def last_report(self) -> Optional[ClosureReport]:
        """Outcome of the last ``close`` (also after a failed one); None before any."""
    def close(self, q: ArrayLike, tol: float = 1e-12, max_iter: int = 50, *, out: Optional[Vec] = None) -> Vec:
        """q with the actuated entries kept and the passive ones solved (the given passive
        values are Newton's starting guess) to a pivot residual below ``tol`` (m). Raises
        ValueError when the loops cannot be closed within ``max_iter`` iterations."""
    def residual(self, q: ArrayLike) -> float:
        """Largest primary (pivot) residual of the closures at q (m)."""
    def constraints(self, q: ArrayLike) -> tuple[Vec, Mat]:
        """(φ, K = ∂φ/∂q): φ of shape (m₁ + m₂,) in m or rad, K of shape (m₁ + m₂, nv); the
        first m₁ = ``rows[0]`` rows are primary (pivot coincidence across each joint axis,
        world-frame distances), the rest secondary (axis alignment, p2p pivots; enforced in
        the primary rows' null space, least squares)."""
    def rank(self, q: ArrayLike) -> int:
        """Number of independent constraints enforced at q (nv − rank = degrees of freedom)."""
    def velocity_map(self, q: ArrayLike, *, out: Optional[Mat] = None) -> Mat:
        """G (nv × na): q̇ = G q̇_a keeps the loops closed (K G = 0 on the primary rows);
        identity on the actuated rows."""
    def gravity(self, q: ArrayLike, *, out: Optional[Vec] = None) -> Vec:
        """Actuated gravity torques Gᵀ g(q) (na; N·m or N) holding the closed mechanism
        still: the gradient of the potential energy along the loops, ∂V/∂q_a."""
    def commands_for(self, q: ArrayLike, tau_a: ArrayLike, *, out: Optional[Vec] = None) -> Vec:
        """The actuated commands u_a with Gᵀ B(q) S_a u_a = τ_a: what to send AMBF so that the
        closed mechanism receives τ_a (AMBF's sliders push at their bodies' COMs)."""
    def mass_matrix(self, q: ArrayLike, *, out: Optional[Mat] = None) -> Mat:
        """M_a = Gᵀ M(q) G (na × na, symmetric positive definite)."""
    def motion(self, q: ArrayLike, qd_a: ArrayLike) -> tuple[Vec, Vec]:
        """(qd, c), both length nv: tree velocities qd = G qd_a and the acceleration offset c
        with q̈ = G q̈_a + c (zero on the actuated rows)."""
    def inverse_dynamics(
        self, q: ArrayLike, qd_a: ArrayLike, qdd_a: ArrayLike, *, out: Optional[Vec] = None
    ) -> Vec:
        """Actuated efforts τ_a = Gᵀ RNEA(q, G qd_a, G qdd_a + c) (na; N·m or N)."""
    def forward_dynamics(
        self, q: ArrayLike, qd_a: ArrayLike, tau_a: ArrayLike, *, out: Optional[Vec] = None
    ) -> Vec:
        """Actuated accelerations q̈_a = M_a⁻¹ (τ_a − Gᵀ RNEA(q, G qd_a, c)) (na)."""
    def to_actuated(self, x: ArrayLike, *, out: Optional[Vec] = None) -> Vec:
        """x[actuated_indices] (nv → na)."""
    def from_actuated(self, x_a: ArrayLike, fill: float = 0.0, *, out: Optional[Vec] = None) -> Vec:
        """na → nv: the actuated entries from x_a, the passive ones ``fill``."""

# --- simulation ----------------------------------------------------------------------------

class AmbfPlant:
    """The robot of a model in a running AMBF 2.0 (or `ambf-force serve`) over ROS 1: the
    root body's State in, its Command out, joints matched by name; arrays in model order
    (docs/ros_bridge.md). `close()` (or deletion) sends zero efforts and releases AMBF's
    step throttle: close it in a `finally` so that Ctrl-C leaves the robot safe."""
    def __init__(self, model: Model, *, master: Optional[str] = None, ns: Optional[str] = None,
                 lockstep: bool = False, reset: bool = False, period: float = 0.001,
                 velocity_filter: str = "raw", connect_timeout: float = 10.0) -> None:
        """Connects (ConnectionError with the reason when AMBF or the master is not there)."""
    def measure(self) -> dict:
        """{"t", "q", "qd", "unmeasured", "freshness": "fresh"|"stale"|"missing", "age"}."""
    def step(self, tau: ArrayLike) -> None:
        """Sends the efforts (model order) and advances (lock-step) or waits one period."""
    def hold(self, tau: ArrayLike) -> None:
        """The command the robot receives until the first step."""
    @property
    def ambf_joints(self) -> list[str]: ...
    @property
    def nv(self) -> int: ...
    def report(self) -> str:
        """Periods, missed states, latencies, faults."""
    def close(self) -> None: ...

class CrtkPlant:
    """Any CRTK arm over ROS 1 (a dVRK arm, or `ambf-force serve MODEL --crtk NS`):
    measured_js in, servo_jf out, joints matched by name; arrays in model order. At
    connection the arm's own gravity compensation is turned off and the arm is enabled,
    homed and waited for at rest. `close()` (or deletion) leaves it holding its position
    (servo_jp)."""
    def __init__(self, model: Model, ns: str, *, master: Optional[str] = None,
                 period: float = 0.001, connect_timeout: float = 10.0) -> None:
        """Connects (ConnectionError with the reason when the arm or the master is not there)."""
    def measure(self) -> dict:
        """{"t", "q", "qd", "unmeasured", "freshness": "fresh"|"stale"|"missing", "age"}."""
    def step(self, tau: ArrayLike) -> None:
        """Sends the efforts (model order) on servo_jf and waits one period."""
    def hold(self, tau: ArrayLike) -> None:
        """The command the arm receives until the first step."""
    @property
    def joints(self) -> list[str]: ...
    @property
    def nv(self) -> int: ...
    def report(self) -> str:
        """Periods, missed states, latencies, faults."""
    def close(self) -> None: ...

class Simulator:
    """Fixed-step reduced-coordinate simulation with AMBF/Bullet semantics: body damping,
    semi-implicit Euler (or RK4), ``latency_steps`` of command latency, inelastic joint
    limits. ``loops`` (models with loop closures): "cut" (the spanning tree alone), "exact"
    (rigid closure: actuated joints integrated, passive ones solved) or "soft" (AMBF's
    Baumgarte closure, ERP 0.1, p2p CFM 0.1). Starts at ``q0`` (default: the neutral pose),
    at rest, t = 0."""
    def __init__(
        self,
        model: Model,
        dt: float = 0.001,
        *,
        integrator: Literal["euler", "rk4"] = "euler",
        body_damping: bool = True,
        latency_steps: int = 1,
        joint_limits: bool = True,
        ideal: bool = False,
        loops: Literal["cut", "exact", "soft"] = "cut",
        q0: Optional[ArrayLike] = None,
        qd0: Optional[ArrayLike] = None,
    ) -> None: ...
    def reset(self, q: Optional[ArrayLike] = None, qd: Optional[ArrayLike] = None) -> None: ...
    def step(self, tau: ArrayLike) -> None:
        """One step of dt with joint efforts tau; ArithmeticError (state kept) on divergence."""
    def hold_command(self, tau: ArrayLike) -> None:
        """Primes the command latency with tau (the command acting before t = 0)."""
    def run(self, tau: ArrayLike, n: int) -> None:
        """n steps holding tau."""
    @property
    def q(self) -> Vec: ...
    @property
    def qd(self) -> Vec: ...
    @property
    def t(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def applied_tau(self) -> Vec:
        """The effort that acted during the last step (after latency)."""
    @property
    def limits_hit(self) -> list[bool]: ...
    @property
    def independent(self) -> list[int]:
        """Model-order coordinates the integrator advances (the actuated ones with
        loops="exact", else all)."""
    def closure_residual(self) -> float:
        """Largest pivot residual of the loop closures now (m); 0 with loops="cut"."""
    def energy(self) -> float:
        """T + V (J)."""
    def add_disturbance(
        self,
        body: Body,
        wrench: ArrayLike,
        t_start: float = 0.0,
        t_end: float = ...,
        point: Optional[ArrayLike] = None,
    ) -> None:
        """Wrench [f; n] (world axes) at the frame (offset by point) for t_start ≤ t < t_end."""
    def clear_disturbances(self) -> None: ...
