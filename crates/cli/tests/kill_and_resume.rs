//! No lost or half-written results (issue 7, item 4): a shaking run of the binary (deposition,
//! rest, shaking, dissipation; CSV records, VTK files, checkpoints by steps and by wall clock) is
//! killed with SIGKILL at moments drawn from a seeded generator, one of them inside the
//! deposition. After each kill every file in the output folder is complete (CSV: header and
//! whole rows of the header's width; JSON parses; VTK XML closed; PNG ends with its IEND chunk;
//! the checkpoint decodes) except the `*.tmp` file of a write the kill cut short, which is never
//! a result. `quicksand run --resume` then finishes the run, removes those temporaries, and
//! every file ends byte for byte as in the run that was never killed (timings aside).

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn quicksand() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_quicksand"));
    c.env("RUST_BACKTRACE", "1");
    c
}

/// The small column of `crates/run/tests/resume_shaking.rs` (40 grains, 4 mm, 50 g) for 1,000
/// fluid steps: 2-4 s on two cores, most of it the checkpoints every 18 ms of wall clock.
const SCENARIO: &str = concat!(
    "[run]\nsteps = 1000\ncsv_every_steps = 30\nvtk_every_steps = 250\n",
    "checkpoint_every_steps = 200\ncheckpoint_every_minutes = 0.0003\n",
    include_str!("../../run/tests/fixtures/small_shaking_column.toml")
);

/// The shaking of [`SCENARIO`]: three cycles instead of the fixture's one.
fn scenario() -> String {
    let s = SCENARIO.replace("cycles = 1,", "cycles = 3,");
    assert!(s.contains("cycles = 3,"));
    s
}

/// Kills: one 40 ms after the start (inside the deposition, which takes about 50 ms, after its
/// first wall-clock checkpoint at 18 ms), then
/// this many at moments uniform over the straight run's duration.
const RANDOM_KILLS: usize = 6;

/// A small deterministic generator (64-bit LCG, Knuth's MMIX constants) for the kill moments.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn run(scenario: &Path, out: &Path) -> std::process::Child {
    quicksand()
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .arg("-q")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap()
}

/// The problem with `name`'s bytes, if any, for a file a killed run left.
fn incomplete(name: &str, bytes: &[u8]) -> Option<String> {
    let text = || String::from_utf8_lossy(bytes).into_owned();
    let ext = name.rsplit('.').next().unwrap_or("");
    match ext {
        "csv" => {
            let t = text();
            if !t.ends_with('\n') {
                return Some("last row not ended".into());
            }
            let mut lines = t.lines();
            let width = lines.next()?.split(',').count();
            lines
                .position(|l| l.split(',').count() != width)
                .map(|k| format!("row {} is not {width} fields wide", k + 1))
        }
        "json" => serde_json::from_slice::<serde_json::Value>(bytes)
            .err()
            .map(|e| e.to_string()),
        "vti" | "vtu" | "pvd" => {
            (!text().trim_end().ends_with("</VTKFile>")).then(|| "VTK XML not closed".to_string())
        }
        "png" => {
            let sig = bytes.starts_with(b"\x89PNG\r\n\x1a\n");
            let end = bytes.len() >= 12 && &bytes[bytes.len() - 8..bytes.len() - 4] == b"IEND";
            (!(sig && end)).then(|| "PNG cut short".to_string())
        }
        "toml" => toml::from_str::<toml::Value>(&text())
            .err()
            .map(|e| e.to_string()),
        "log" => (!bytes.is_empty() && !bytes.ends_with(b"\n"))
            .then(|| "last log line not ended".to_string()),
        "qsc" => quicksand_output::checkpoint::decode_checkpoint(bytes, Path::new(name))
            .err()
            .map(|e| e.to_string()),
        _ => Some("a file no run writes".into()),
    }
}

/// The folder's files, with the fields that differ between runs (wall-clock timings, the
/// folder's own path) set aside; the log and the checkpoints are left out.
fn results(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let root = std::fs::canonicalize(dir).unwrap().display().to_string();
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if name == "run.log" || name.ends_with(".qsc") {
            continue;
        }
        let mut bytes = std::fs::read(dir.join(&name)).unwrap();
        let mut json = |edit: &dyn Fn(&mut serde_json::Value)| {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            edit(&mut v);
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        };
        match name.as_str() {
            "summary.json" => json(&|v| {
                for k in ["wall_s", "mlups", "time_breakdown_s"] {
                    v[k] = 0.into();
                }
            }),
            "deposit.json" => json(&|v| v["wall_s"] = 0.into()),
            "derived.json" => json(&|v| v["soil"]["deposition"]["wall_s"] = 0.into()),
            "scenario.toml" => {
                let t = String::from_utf8(bytes).unwrap().replace(&root, "<out>");
                bytes = t.into_bytes();
            }
            _ => {}
        }
        out.insert(name, bytes);
    }
    out
}

#[test]
fn a_run_killed_at_random_moments_leaves_complete_files_and_resumes_to_the_same_results() {
    let work = tempfile::tempdir().unwrap();
    let file = work.path().join("s.toml");
    std::fs::write(&file, scenario()).unwrap();
    let straight = work.path().join("straight");
    let t0 = Instant::now();
    assert!(run(&file, &straight).wait().unwrap().success());
    let duration = t0.elapsed();
    let expected = results(&straight);
    assert!(expected.contains_key("layers.csv") && expected.contains_key("fluid_001000.vti"));

    let mut rng = Lcg(20261214);
    let mut moments = vec![Duration::from_millis(40)];
    moments.extend((0..RANDOM_KILLS).map(|_| duration.mul_f64(rng.uniform())));
    let mut resumed = 0;
    for (k, at) in moments.iter().enumerate() {
        let out = work.path().join(format!("killed_{k}"));
        let mut child = run(&file, &out);
        std::thread::sleep(*at);
        let _ = child.kill();
        let finished = child.wait().unwrap().success();
        if !out.join("scenario.toml").exists() {
            // Killed before the run wrote anything worth resuming; nothing else may be there.
            let left: Vec<_> = std::fs::read_dir(&out)
                .map(|d| d.map(|e| e.unwrap().file_name()).collect())
                .unwrap_or_default();
            assert!(
                left.iter().all(|n| n == "run.log"),
                "kill {k} at {at:?}: {left:?}"
            );
            continue;
        }
        for e in std::fs::read_dir(&out).unwrap() {
            let name = e.unwrap().file_name().into_string().unwrap();
            if name.ends_with(".tmp") {
                continue;
            }
            let bytes = std::fs::read(out.join(&name)).unwrap();
            if let Some(why) = incomplete(&name, &bytes) {
                panic!("kill {k} at {at:?}: {name}: {why}");
            }
        }
        if !finished {
            let status = quicksand()
                .arg("run")
                .arg("--resume")
                .arg(&out)
                .arg("-q")
                .status()
                .unwrap();
            assert!(status.success(), "kill {k} at {at:?}: resume failed");
            resumed += 1;
        }
        let got = results(&out);
        assert!(
            got.keys().all(|n| !n.ends_with(".tmp")),
            "kill {k}: temporaries left after the resume"
        );
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            expected.keys().collect::<Vec<_>>(),
            "kill {k} at {at:?}"
        );
        for (name, bytes) in &expected {
            assert!(got[name] == *bytes, "kill {k} at {at:?}: {name} differs");
        }
    }
    assert!(
        resumed >= 4,
        "only {resumed} of the kills interrupted the run"
    );
}
