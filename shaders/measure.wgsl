// Reductions for one row of stress_strain.csv and the run guard: wall forces, kinetic energy, largest |u| and |v|.
// One workgroup of MEASURE_THREADS invocations; each sums a fixed stride of elements and a fixed
// tree combines them, so the result does not depend on scheduling, nor on where in the buffers
// the elements sit (a scene's own buffers, or its range in an ensemble's).

const MEASURE_THREADS: u32 = 256u;

var<workgroup> part_wall: array<vec4<f32>, MEASURE_THREADS>;
var<workgroup> part_ke: array<f32, MEASURE_THREADS>;
var<workgroup> part_u: array<f32, MEASURE_THREADS>;
var<workgroup> part_v: array<f32, MEASURE_THREADS>;
var<workgroup> part_bad: array<u32, MEASURE_THREADS>;

fn not_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) == 0x7f800000u;
}

// Invocation `t`'s part of the reduction over elements `first..first + n` into `measures[row]`;
// every invocation of the workgroup calls it (it holds barriers).
fn measure_into(t: u32, first: u32, n: u32, row: u32) {
    var wall = vec4<f32>(0.0);
    var ke = 0.0;
    var mu = 0.0;
    var mv = 0.0;
    var bad = 0u;
    for (var i = first + t; i < first + n; i += MEASURE_THREADS) {
        let k = kin[i];
        wall += contacts[i].wall;
        ke += dot(k.v, k.v);
        mu = max(mu, length(k.u));
        mv = max(mv, length(k.v));
        if not_finite(k.u.x) || not_finite(k.u.y) || not_finite(k.v.x) || not_finite(k.v.y) {
            bad = 1u;
        }
    }
    part_wall[t] = wall;
    part_ke[t] = ke;
    part_u[t] = mu;
    part_v[t] = mv;
    part_bad[t] = bad;
    for (var s = MEASURE_THREADS / 2u; s > 0u; s >>= 1u) {
        workgroupBarrier();
        if t < s {
            part_wall[t] += part_wall[t + s];
            part_ke[t] += part_ke[t + s];
            part_u[t] = max(part_u[t], part_u[t + s]);
            part_v[t] = max(part_v[t], part_v[t + s]);
            part_bad[t] = part_bad[t] | part_bad[t + s];
        }
    }
    if t == 0u {
        measures[row] = Measure(part_wall[0], 0.5 * params.mass * part_ke[0], part_u[0], part_v[0], part_bad[0]);
    }
}
