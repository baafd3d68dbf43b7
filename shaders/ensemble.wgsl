// An ensemble: many scenes of the same switches packed into one set of buffers, one workgroup
// per scene (src/gpu/ensemble). Member `w`'s elements are `e0..e0 + n_elements` of the packed
// arrays and its bonds `b0..b0 + n_bonds`; its statics were packed with those offsets added, so
// the kernels of phases.wgsl run unchanged on packed indices. Its parameters live in the member
// table, copied into the private `params` the kernels read.

struct Member {
    params: Params,
    // First packed element and bond of the member.
    e0: u32,
    b0: u32,
    // First of its time steps in `member_steps` this batch, and time steps per compressive step.
    slot0: u32,
    substeps: u32,
    // Compressive steps it runs this batch (0: it sits this batch out), and its first `measures` row.
    rows: u32,
    row0: u32,
    pad0: u32,
    pad1: u32,
}

// The row of the batch one dispatch runs, at a dynamic offset (one 256-byte slot per row).
struct BatchRow {
    row: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

var<private> params: Params;
@group(0) @binding(0) var<storage, read> members: array<Member>;
@group(0) @binding(12) var<storage, read> member_steps: array<StepCtx>;
// Compressive steps each member has completed in the batch (a count, so a row cut short
// anywhere in the batch shows): lavapipe ends every loop of an invocation after 65,535
// iterations in all, without a word (a few hundred time steps of the 618-element front-end
// scene in one workgroup), so the host checks every member got to the end of every row.
@group(0) @binding(13) var<storage, read_write> progress: array<u32>;
@group(1) @binding(0) var<uniform> batch_row: BatchRow;

// Workgroup `w` runs member `w`'s compressive step `batch_row.row` of the batch, its time
// steps as the fused path of one scene does (a fixed stride of bonds, then of elements, per
// invocation, barriers between), then its measure row. One dispatch per compressive step, as
// that path makes, keeps each dispatch short. The workgroup is MEASURE_THREADS wide so that the
// reduction is the one a scene's own `measure` dispatch makes.
@compute @workgroup_size(MEASURE_THREADS)
fn ensemble_steps(@builtin(workgroup_id) wid: vec3<u32>, @builtin(local_invocation_index) t: u32) {
    let m = members[wid.x];
    let k = batch_row.row;
    if k >= m.rows {
        return;
    }
    params = m.params;
    let b_end = m.b0 + m.params.n_bonds;
    let e_end = m.e0 + m.params.n_elements;
    let first = m.slot0 + k * m.substeps;
    for (var s = first; s < first + m.substeps; s++) {
        let c = member_steps[s];
        for (var b = m.b0 + t; b < b_end; b += MEASURE_THREADS) {
            bond_item(b, c);
        }
        storageBarrier();
        workgroupBarrier();
        for (var i = m.e0 + t; i < e_end; i += MEASURE_THREADS) {
            element_item(i, c);
        }
        storageBarrier();
        workgroupBarrier();
    }
    measure_into(t, m.e0, m.params.n_elements, m.row0 + k);
    if t == 0u {
        progress[wid.x] += 1u;
    }
}
