//! `cargo afl fuzz -i fuzz/seeds/job_spec -o fuzz/out/job_spec target/release/job_spec` (see benches/README.md).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        mammasim_fuzz::run("job_spec", data);
    });
}
