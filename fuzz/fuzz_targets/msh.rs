//! `cargo afl fuzz -i fuzz/seeds/msh -o fuzz/out/msh target/release/msh` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("msh", data);
    });
}
