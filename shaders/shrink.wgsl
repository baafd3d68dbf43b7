// Twin of src/cpu/shrink.rs: applies this step's compaction to the element's radius (a count).

fn shrink(i: u32) {
    if flags[i].event != 0u {
        flags[i].compactions += 1u;
    }
}
