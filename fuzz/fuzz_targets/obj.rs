//! `cargo afl fuzz -i fuzz/seeds/obj -o fuzz/out/obj target/release/obj` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("obj", data);
    });
}
