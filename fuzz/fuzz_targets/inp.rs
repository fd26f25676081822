//! `cargo afl fuzz -i fuzz/seeds/inp -o fuzz/out/inp target/release/inp` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("inp", data);
    });
}
