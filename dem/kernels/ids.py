"""Integer constants shared by the Python classes and the numba kernels: parallel options,
wall kinds, the columns of the pair and wall tables, the specialisation code and the status
codes of the step loop.

The sub-model ids themselves are not here: each sub-model's row in the registry
(:mod:`dem.kernels.registry`) gets its id from its place in its slot.
"""

from ..errors import DemInputError

#: numba parallel options: only explicit ``prange`` loops become parallel regions; numpy
#: array expressions stay serial (each implicit parallel region costs seconds of compilation)
PARALLEL = dict(
    prange=True,
    comprehension=False,
    numpy=False,
    reduction=False,
    setitem=False,
    stencil=False,
    fusion=False,
    inplace_binop=False,
)

#: the id of every slot's ``"none"`` row (the first of its slot)
NONE = 0

# wall kinds (bit mask of the kinds present in a scene) ------------------------------------
WALL_PLANE = 1
WALL_REVOLVED = 2  # a segment revolved about an axis: disc, cylinder, cone/funnel

# columns of the pair parameter table params[mat_i, mat_j, :] ------------------------------
P_ESTAR = 0  # effective Young's modulus E* [Pa]
P_GSTAR = 1  # effective shear modulus G* [Pa]
P_DAMP = 2  # -2 sqrt(5/6) beta  [-], >= 0
P_MUS = 3  # sliding friction mu_s [-]
P_MUR = 4  # rolling friction mu_r [-]
P_GAMMA = 5  # surface energy gamma = w_jkr [J/m^2]
P_ROLL_DAMP = 6  # rolling viscous damping ratio eta_r of the EPSD model [-]
P_ETA_N0 = 7  # viscoelastic damping prefactor eta_n0 [1/(m s)]
P_K_ROLL = 8  # sds rolling spring k_roll [N/m] (torque stiffness k_roll r*^2)
P_GAMMA_ROLL = 9  # sds rolling dashpot gamma_roll [kg/s] (torque damping gamma_roll r*^2)
NPARAM = 10  # columns of the table; dem.kernels.contact.pair_params loads them all

# columns of the wall table walls[k, :] -----------------------------------------------------
W_KIND = 0
W_MAT = 1
W_P = 2  # 2,3,4: a point (plane: on the plane; revolved: on the axis)
W_A = 5  # 5,6,7: unit vector (plane: normal into the domain; revolved: axis)
W_S0 = 8  # revolved: segment start (axial coordinate s0, radius r0)
W_R0 = 9
W_S1 = 10  # revolved: segment end (s1, r1)
W_R1 = 11
NWALL = 12

# the specialisation code ------------------------------------------------------------------
# One integer encodes the whole combination, SLOT_BITS per slot (slot k at bits
# k*SLOT_BITS..) and the wall mask above them, so that a single numba literal specialises
# every kernel: the slot dispatchers of dem.kernels.registry read a slot's id from the
# literal at typing time and compile in only that sub-model's kernel.
NSLOTS = 6
SLOT_BITS = 6  # up to 64 sub-models per slot
SLOT_MASK = (1 << SLOT_BITS) - 1
SHIFT_WALLS = NSLOTS * SLOT_BITS
WALL_BITS = 4
SHIFT_FREEZE = SHIFT_WALLS + WALL_BITS  # one bit: freezing on (dem.kernels.freeze)


def encode(*ids_and_walls, freeze=False):
    """The specialisation code of the sub-model ids of the slots (in the order of
    :data:`dem.kernels.registry.SLOTS`) and the wall-kind mask, given last; ``freeze``
    sets the freezing bit (off: the code, and the step compiled for it, are those of a
    step without freezing)."""
    *slot_ids, wall_mask = ids_and_walls
    if len(slot_ids) != NSLOTS:
        raise DemInputError(f"encode: {len(slot_ids)} slot ids given, {NSLOTS} slots")
    code = 0
    for k, v in enumerate(slot_ids):
        if not 0 <= v <= SLOT_MASK:
            raise DemInputError(f"encode: id {v} of slot {k} is outside 0..{SLOT_MASK}")
        code |= v << (k * SLOT_BITS)
    if not 0 <= wall_mask < 1 << WALL_BITS:
        raise DemInputError(f"encode: wall mask {wall_mask} is outside 0..{(1 << WALL_BITS) - 1}")
    return code | wall_mask << SHIFT_WALLS | int(bool(freeze)) << SHIFT_FREEZE


# status codes returned by the step loop ---------------------------------------------------
OK = 0
NONFINITE = 1
OVERLAP = 2
