//! `cargo afl fuzz -i fuzz/seeds/csv -o fuzz/out/csv target/release/csv` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("csv", data);
    });
}
