// Twin of src/cpu/front_end.rs: which end of a bond is ahead of the band (reading shrink = front_end).

fn compacted_neighbours(e: u32, other: u32) -> u32 {
    let s = elem_static[e];
    var n = 0u;
    for (var k = s.adj_start; k < s.adj_end; k++) {
        let entry = adj[k];
        let bs = bond_static[entry >> 1u];
        let j = select(bs.i, bs.j, (entry & 1u) == 0u);
        if j != other && flags[j].compactions > 0u {
            n += 1u;
        }
    }
    return n;
}

fn front_end(b: u32) {
    if !SHRINK_FRONT_END {
        return;
    }
    let s = bond_static[b];
    let max = params.max_compactions;
    let open_i = flags[s.i].compactions < max;
    let open_j = flags[s.j].compactions < max;
    let n_i = compacted_neighbours(s.i, s.j);
    let n_j = compacted_neighbours(s.j, s.i);
    var marks = 0u;
    if open_i && (!open_j || n_i <= n_j) {
        marks |= FRONT_I;
    }
    if open_j && (!open_i || n_j <= n_i) {
        marks |= FRONT_J;
    }
    bond_status[b] |= marks;
}
