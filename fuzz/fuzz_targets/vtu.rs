//! `cargo afl fuzz -i fuzz/seeds/vtu -o fuzz/out/vtu target/release/vtu` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("vtu", data);
    });
}
