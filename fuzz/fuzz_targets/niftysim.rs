//! `cargo afl fuzz -i fuzz/seeds/niftysim -o fuzz/out/niftysim target/release/niftysim` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("niftysim", data);
    });
}
