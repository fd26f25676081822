//! What the bench binaries share: each mesh size runs in a child process of its own, so that
//! the peak resident memory it reports (VmHWM) is that size's.

use std::process::Command;

/// Peak resident memory of this process, MB (NaN where /proc is missing).
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// The bench's `main`: `--one LABEL` runs one size in this process (`run_one` prints its table
/// row); otherwise `header` is printed and every size of `labels` (or of `--sizes a,b`) runs in
/// a child process.
pub fn run_sizes(labels: &[&str], header: &str, run_one: impl Fn(&str)) {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--one") {
        run_one(&args[i + 1]);
        return;
    }
    let sizes: Vec<String> = match args.iter().position(|a| a == "--sizes") {
        Some(i) => args[i + 1].split(',').map(str::to_string).collect(),
        None => labels.iter().map(|s| s.to_string()).collect(),
    };
    let columns = header.matches('|').count().saturating_sub(1);
    println!("{header}");
    println!("|{}", "---|".repeat(columns));
    let exe = std::env::current_exe().expect("own path");
    for label in sizes {
        let out = Command::new(&exe)
            .args(["--one", &label])
            .output()
            .expect("child runs");
        print!("{}", String::from_utf8_lossy(&out.stdout));
        if !out.status.success() {
            eprintln!("{}", String::from_utf8_lossy(&out.stderr));
        }
    }
}
