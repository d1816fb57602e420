"""Integer ids shared by the Python model registry and the numba kernels.

The registry in :mod:`dem.models` maps keywords to these ids; kernels branch on them and,
because the ids arrive as compile-time literals, the branches not taken are compiled out.
"""

#: numba parallel options: only explicit ``prange`` loops become parallel regions; numpy
#: array expressions stay serial (each implicit parallel region costs seconds of compilation)
PARALLEL = dict(prange=True, comprehension=False, numpy=False, reduction=False,
                setitem=False, stencil=False, fusion=False, inplace_binop=False)

# slot values --------------------------------------------------------------------------
NONE = 0
#: normal: Hertz (eq. 7)
HERTZ = 1
#: damping: Tsuji/EDEM viscoelastic form (eq. 10 and 17) with the tangent stiffnesses S_n, S_t
TSUJI = 1
#: tangential: Mindlin no-slip spring with history and Coulomb cap (eq. 13-16)
MINDLIN = 1
#: cohesion: JKR (eq. 18) with hysteresis down to delta_c; the sliding and rolling limits
#: load the net JKR force (eq. 16 as printed)
JKR = 1
#: cohesion: the same JKR force; the limits load |F_n + 2 F_c|, F_c = 3 pi gamma r* the
#: pull-off force (Thornton & Yin 1991, as LAMMPS's JKR)
JKR_THORNTON = 2
#: cohesion: the same JKR force; the limits load the Hertz force of the overlap,
#: 4/3 E* sqrt(r*) delta^(3/2) for delta > 0 and nothing in tension
JKR_OVERLAP = 3
#: rolling: constant directional torque, the paper's model 1 (eq. 20)
CDT = 1
#: rolling: against the pair's relative angular velocity, the paper's model 2 (eq. 21)
RELATIVE = 2
#: rolling: elastic-plastic spring-dashpot (Ai et al. 2011, type C)
EPSD = 3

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
NPARAM = 7  # dem.kernels.contact.pair_params loads exactly these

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

# one integer encodes the whole combination (2 bits per slot), so that a single numba
# literal specialises every kernel; decode it *inside* prange bodies, where the constant
# reaches the outlined loop and the branches of unused sub-models are compiled out
SHIFT_NORMAL = 0
SHIFT_DAMPING = 2
SHIFT_TANGENTIAL = 4
SHIFT_COHESION = 6
SHIFT_ROLLING = 8
SHIFT_WALLS = 10


def encode(normal, damping, tangential, cohesion, rolling, wall_mask):
    """The specialisation code of a combination of sub-model ids and wall kinds."""
    for v in (normal, damping, tangential, cohesion, rolling, wall_mask):
        assert 0 <= v < 4
    return (normal << SHIFT_NORMAL | damping << SHIFT_DAMPING | tangential << SHIFT_TANGENTIAL
            | cohesion << SHIFT_COHESION | rolling << SHIFT_ROLLING | wall_mask << SHIFT_WALLS)


# status codes returned by the step loop ---------------------------------------------------
OK = 0
NONFINITE = 1
OVERLAP = 2
