//! `cargo afl fuzz -i fuzz/seeds/vtk -o fuzz/out/vtk target/release/vtk` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("vtk", data);
    });
}
