//! `cargo afl fuzz -i fuzz/seeds/trc -o fuzz/out/trc target/release/trc` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("trc", data);
    });
}
