//! `cargo afl fuzz -i fuzz/seeds/stl -o fuzz/out/stl target/release/stl` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("stl", data);
    });
}
