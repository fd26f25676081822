//! `cargo afl fuzz -i fuzz/seeds/json_mesh -o fuzz/out/json_mesh target/release/json_mesh` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("json_mesh", data);
    });
}
