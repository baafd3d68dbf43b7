# YADE throughput twin of cbdem's small model (docs/model.md §1-§5).
#
#   yade -n -j1 -x scripts/yade/small_lattice.py STEPS
#   yade -n -j2 -x scripts/yade/small_lattice.py STEPS
#
# Builds 13 rows x 48 columns (618) spheres of d = 1 mm in one hexagonal
# close-packed layer at z = 0, bonds every touching pair (CohFrictMat, normal +
# shear springs with tensile / shear strength, no moments), confines motion to
# translations in the x-y plane, and squeezes the lattice with four smooth
# rigid box walls moving at cbdem's constant rates. Timed: O.run(STEPS, True)
# after 100 warm-up steps. Prints one result line on stdout:
#   yade elements=N bonds=B steps=S wall_s=T element_steps_per_s=N*S/T
# and its checks (threads, max velocity, intact bonds, collider runs) on stderr.
#
# Environment overrides (all optional):
#   YADE_STEPS    timed steps if no argument is given (default 2000)
#   YADE_ROWS, YADE_COLUMNS   lattice size (default 13, 48; 27, 96 = large model)
#   YADE_DT       time step in s, or "pwave" for 0.5 x PWaveTimeStep (default 4e-8, cbdem's)
#   YADE_DAMPING  viscous (default: LinearDragEngine, F = -eta v, eta = 0.5023 N s/m as cbdem)
#                 | local (NewtonIntegrator Cundall damping 0.1) | none
#   YADE_BLOCKED  blockedDOFs of the spheres (default "zXYZ": x, y translation only, as cbdem)
#   YADE_WARMUP   warm-up steps before timing (default 100)
#   YADE_UPDATE_ROTATIONS  1: let ScGeom6D track relative rotations (default 0: unused here)
import math
import os
import sys
import time

from yade import O, utils
from yade.wrapper import (
    Bo1_Box_Aabb, Bo1_Sphere_Aabb, CohFrictMat, ForceResetter, Ig2_Box_Sphere_ScGeom6D,
    Ig2_Sphere_Sphere_ScGeom6D, InsertionSortCollider, InteractionLoop,
    Ip2_CohFrictMat_CohFrictMat_CohFrictPhys, Law2_ScGeom6D_CohFrictPhys_CohesionMoment,
    LinearDragEngine, NewtonIntegrator,
)
from yade.utils import PWaveTimeStep

# ---- parameters of cbdem's reference rock (docs/model.md §2, §3, §5) ----
# The 3-D conversion of docs/model.md §2 (cbdem's default), from
# E = 15 GPa, nu = 0.16, Tu = 10 MPa, Cu = 180 MPa, mu_i = 1, d = 1 mm:
# Kn = 7.799e6 N/m, Ks = 1.345e6 N/m, Fb = 3.19 N, Fs0 = 13.18 N, mu_p = 0.396.
D = 1e-3                     # element diameter (m)
R = D / 2
E_ROCK, NU, TU, CU, MU_I = 15e9, 0.16, 10e6, 180e6, 1.0
S2 = math.sqrt(2.0)
KN = S2 * E_ROCK * D / (4 * (1 - 2 * NU))                              # bond normal stiffness (N/m)
KS = S2 * (1 - 5 * NU) * E_ROCK * D / (4 * (1 + NU) * (1 - 2 * NU))    # bond shear stiffness (N/m)
KW = KN                                                                # wall stiffness (N/m), Kw = Kn
_I = (math.sqrt(1 + MU_I ** 2) + MU_I) ** 2
MU_P = (-2 * S2 + S2 * _I) / (2 + 2 * _I)                              # bond / contact friction coefficient
FB = (3 * KN + KS) / (6 * S2 * (KN + KS)) * TU * D ** 2                # tensile bond strength (N)
FS0 = (1 - S2 * MU_P) / 6 * CU * D ** 2                                # shear bond strength at Fn = 0 (N)
RHO_CBDEM = 2250.0           # cbdem density; element mass m = rho*sqrt(2)*d^3/2
ETA = 0.5023                 # viscous damping (N s/m)
DT_CBDEM = 4e-8              # cbdem time step (s)
WALL_TB_PER_STEP = 2.04e-9 / 50   # top/bottom wall travel per time step (m)
WALL_LR_PER_STEP = 6.13e-10 / 50  # side wall travel per time step (m)

# ---- mapping to YADE (Ip2_CohFrictMat_CohFrictMat_CohFrictPhys) ----
# kn = 2 Ea Ra Eb Rb / (Ea Ra + Eb Rb) = E R for equal spheres; ks = poisson * kn;
# normalAdhesion = normalCohesion * R^2, shearAdhesion = shearCohesion * R^2;
# shear limit = shearAdhesion + Fn tan(frictionAngle) (cohesionDisablesFriction off).
YOUNG = KN / R               # 1.560e10 Pa -> kn = Kn = 7.799e6 N/m
POISSON = KS / KN            # 0.17241    -> ks = Ks = 1.345e6 N/m
MASS = RHO_CBDEM * math.sqrt(2.0) * D ** 3 / 2.0
DENSITY = MASS / (4.0 / 3.0 * math.pi * R ** 3)   # 3038.7 kg/m^3 -> same mass as cbdem

rows = int(os.environ.get("YADE_ROWS", "13"))
columns = int(os.environ.get("YADE_COLUMNS", "48"))
steps = int(sys.argv[1]) if len(sys.argv) > 1 else int(os.environ.get("YADE_STEPS", "2000"))
if steps < 1:
    raise SystemExit("STEPS must be >= 1 (O.run(0) would run forever)")
warmup = int(os.environ.get("YADE_WARMUP", "100"))
damping = os.environ.get("YADE_DAMPING", "viscous")
blocked = os.environ.get("YADE_BLOCKED", "zXYZ")
update_rotations = os.environ.get("YADE_UPDATE_ROTATIONS", "0") == "1"
dt_opt = os.environ.get("YADE_DT", str(DT_CBDEM))

bondMat = O.materials.append(CohFrictMat(
    young=YOUNG, poisson=POISSON, density=DENSITY, frictionAngle=math.atan(MU_P),
    isCohesive=True, fragile=True, momentRotationLaw=False,
    normalCohesion=FB / R ** 2, shearCohesion=FS0 / R ** 2, label="bond"))
# Walls: smooth (no friction, ks = 0 via poisson = 0), never cohesive. The box-sphere
# geometry takes both reference radii equal to the sphere's, so kn = E R = Kw = Kn.
wallMat = O.materials.append(CohFrictMat(
    young=YOUNG, poisson=0.0, density=DENSITY, frictionAngle=0.0,
    isCohesive=False, momentRotationLaw=False, label="wall"))

# ---- lattice (docs/model.md §1): even rows `columns` from x = d/2, odd rows one fewer from x = d ----
h = D * math.sqrt(3.0) / 2.0
sphere_ids = []
for r in range(rows):
    n = columns if r % 2 == 0 else columns - 1
    x0 = R if r % 2 == 0 else D
    for i in range(n):
        b = utils.sphere((x0 + i * D, r * h, 0.0), R, material=bondMat, mask=6)
        b.state.blockedDOFs = blocked
        sphere_ids.append(O.bodies.append(b))
N = len(sphere_ids)

# ---- four walls touching the outer elements (x in [0, columns d], y in [-R, (rows-1) h + R]) ----
W = columns * D
y_bot, y_top = -R, (rows - 1) * h + R
t = D   # wall half thickness
half_w, half_h = W / 2 + 2 * D, (y_top - y_bot) / 2 + 2 * D
yc = (y_top + y_bot) / 2
# groupMask: spheres 6 meet both wall pairs (2: top/bottom, 4: sides); walls never meet each other
walls = {
    "bottom": (utils.box((W / 2, y_bot - t, 0), (half_w, t, D), fixed=True, material=wallMat, mask=2), (0, +1)),
    "top":    (utils.box((W / 2, y_top + t, 0), (half_w, t, D), fixed=True, material=wallMat, mask=2), (0, -1)),
    "left":   (utils.box((-t, yc, 0), (t, half_h, D), fixed=True, material=wallMat, mask=4), (+1, 0)),
    "right":  (utils.box((W + t, yc, 0), (t, half_h, D), fixed=True, material=wallMat, mask=4), (-1, 0)),
}
wall_ids = {k: O.bodies.append(b) for k, (b, _) in walls.items()}

# ---- engines ----
# updateRotations=False: the relative rotations of ScGeom6D feed only the moment
# law, which is off (momentRotationLaw=False) and rotations are blocked anyway.
ig_ss = Ig2_Sphere_Sphere_ScGeom6D(interactionDetectionFactor=1.01, updateRotations=update_rotations)
ig_bs = Ig2_Box_Sphere_ScGeom6D(interactionDetectionFactor=1.01)
bo_s = Bo1_Sphere_Aabb(aabbEnlargeFactor=1.01)
ip2 = Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False)
# verletDist = 0.2 R = 1e-4 m for every body (targetInterv=-1: no per-body
# shrinking), more than the whole 18,000-compressive-step wall travel
# (3.7e-5 m), so the collider sorts at the start and then practically never;
# the swept boxes of next-nearest sites (sqrt(3) d away) do not overlap, so only
# the touching pairs are ever candidate pairs.
collider = InsertionSortCollider([bo_s, Bo1_Box_Aabb()], verletDist=0.2 * R, targetInterv=-1)
engines = [
    ForceResetter(),
    collider,
    InteractionLoop([ig_ss, ig_bs], [ip2], [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=False)]),
]
if damping == "viscous":
    # F = -6 pi nu r v = -eta v with nu = eta / (6 pi R)
    engines.append(LinearDragEngine(ids=sphere_ids, nu=ETA / (6 * math.pi * R)))
newton = NewtonIntegrator(damping=0.1 if damping == "local" else 0.0, gravity=(0, 0, 0))
engines.append(newton)
O.engines = engines

if dt_opt == "pwave":
    O.dt = 0.5 * PWaveTimeStep()
else:
    O.dt = float(dt_opt)
for k, (b, (sx, sy)) in walls.items():
    v = (WALL_TB_PER_STEP if sy else WALL_LR_PER_STEP) / O.dt
    O.bodies[wall_ids[k]].state.vel = (sx * v, sy * v, 0)

# ---- first step: find the touching pairs, bond them, then back to exact contact detection ----
O.step()
ig_ss.interactionDetectionFactor = 1.0
ig_bs.interactionDetectionFactor = 1.0
bo_s.aabbEnlargeFactor = 1.0
wall_set = set(wall_ids.values())


def is_wall(i):
    return i.id1 in wall_set or i.id2 in wall_set


bonds = sum(1 for i in O.interactions if i.isReal and not is_wall(i) and not i.phys.cohesionBroken)
kn_bond = [i.phys.kn for i in O.interactions if i.isReal and not is_wall(i)]
ks_bond = [i.phys.ks for i in O.interactions if i.isReal and not is_wall(i)]

# ---- warm-up, then the timed run ----
if warmup > 0:  # O.run(0) would run forever
    O.run(warmup, True)
sorts_before = collider.numAction
t0 = time.perf_counter()
O.run(steps, True)
wall_s = time.perf_counter() - t0

vmax = max(O.bodies[i].state.vel.norm() for i in sphere_ids)
intact = sum(1 for i in O.interactions if i.isReal and not is_wall(i) and not i.phys.cohesionBroken)
kn_wall = [i.phys.kn for i in O.interactions if i.isReal and is_wall(i)] or [float("nan")]
if abs(max(kn_wall) / KW - 1) > 1e-6 or abs(min(kn_bond) / KN - 1) > 1e-6 or abs(max(ks_bond) / KS - 1) > 1e-6:
    sys.stderr.write("yade_check WARNING: stiffness differs from cbdem's Kn/Ks/Kw\n")
# wall stresses as cbdem defines them (docs/model.md §6), from the top and left walls
f_top = abs(O.forces.f(wall_ids["top"])[1])
f_left = abs(O.forces.f(wall_ids["left"])[0])
width = O.bodies[wall_ids["right"]].state.pos[0] - O.bodies[wall_ids["left"]].state.pos[0] - 2 * t
height = O.bodies[wall_ids["top"]].state.pos[1] - O.bodies[wall_ids["bottom"]].state.pos[1] - 2 * t
sys.stderr.write(
    "yade_check threads=%d dt=%.3e pwave_dt=%.3e kn=%.7g..%.7g ks=%.7g..%.7g mass=%.7g "
    "wall_contacts_end=%d kn_wall=%.4g bonds_start=%d bonds_intact_end=%d collider_runs_timed=%d "
    "max_sphere_v=%.3e m/s sigma_yy=%.5g Pa sigma_xx=%.5g Pa damping=%s blockedDOFs=%s iter=%d\n"
    % (O.numThreads, O.dt, PWaveTimeStep(), min(kn_bond), max(kn_bond), min(ks_bond), max(ks_bond),
       O.bodies[sphere_ids[0]].state.mass, len(kn_wall) if kn_wall[0] == kn_wall[0] else 0, max(kn_wall),
       bonds, intact, collider.numAction - sorts_before, vmax, f_top / (width * D), f_left / (height * D),
       damping, blocked, O.iter))
print("yade elements=%d bonds=%d steps=%d wall_s=%.4f element_steps_per_s=%.4g"
      % (N, bonds, steps, wall_s, N * steps / wall_s))
sys.stdout.flush()
