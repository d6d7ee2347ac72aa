//! `mpirun -np N quicksand run` of a fluid scenario (issue 23): on 2, 3 and 4 ranks the binary
//! writes the files of the run on one rank byte for byte (timings and run.log aside), a
//! checkpoint written on 2 ranks resumes on 1 and on 4 with the same files, and a lattice too
//! thin for the ranks stops every rank with one message; a coupled run and a short soil job
//! (deposit, rest, shaking, dissipation) on 2 ranks write the files of one.
//!
//! Only with `--features mpi` (`.ci/run` builds it and runs this file); needs Open MPI's
//! `mpirun` (`.ci/install-mpi`). Four ranks on two cores run oversubscribed.

#![cfg(feature = "mpi")]

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

/// The small fluid run of the tests on several ranks (its header says what it holds).
const SCENARIO: &str = include_str!("../../run/tests/fixtures/fluid_slabs.toml");

fn quicksand(ranks: Option<usize>) -> Command {
    let bin = env!("CARGO_BIN_EXE_quicksand");
    let mut c = match ranks {
        None => Command::new(bin),
        Some(n) => {
            let mut c = Command::new("mpirun");
            c.args(["--oversubscribe", "-np", &n.to_string(), bin]);
            c
        }
    };
    // CI runs as root, which Open MPI refuses unless told.
    c.env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1")
        // Waiting ranks give their core away: four ranks share two cores here.
        .env("OMPI_MCA_mpi_yield_when_idle", "1");
    c
}

fn run(ranks: Option<usize>, args: &[&str]) -> Output {
    quicksand(ranks).args(args).output().expect("mpirun starts")
}

/// Every file of the folder but run.log; the timings blanked (in summary.json, and the
/// deposition's in deposit.json and derived.json), the folder's own path in scenario.toml
/// replaced by `<out>`.
fn contents(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().into_string().unwrap();
        if name == "run.log" {
            continue;
        }
        let mut bytes = std::fs::read(e.path()).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            for key in ["wall_s", "mlups", "time_breakdown_s"] {
                if v.get(key).is_some() {
                    v[key] = 0.into();
                }
            }
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        if name == "deposit.json" || name == "derived.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            if v.get("wall_s").is_some() {
                v["wall_s"] = 0.into();
            }
            if v.pointer("/soil/deposition/wall_s").is_some() {
                v["soil"]["deposition"]["wall_s"] = 0.into();
            }
            bytes = serde_json::to_vec_pretty(&v).unwrap();
        }
        if name == "scenario.toml" {
            let root = std::fs::canonicalize(dir).unwrap().display().to_string();
            let text = String::from_utf8(bytes).unwrap().replace(&root, "<out>");
            bytes = text.into_bytes();
        }
        out.insert(name, bytes);
    }
    out
}

fn assert_same(got: &BTreeMap<String, Vec<u8>>, reference: &BTreeMap<String, Vec<u8>>, what: &str) {
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        reference.keys().collect::<Vec<_>>(),
        "{what}"
    );
    for (name, bytes) in reference {
        assert!(got[name] == *bytes, "{name} differs: {what}");
    }
}

fn ok(o: &Output, what: &str) {
    assert!(
        o.status.success(),
        "{what}: {}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

#[test]
fn runs_on_two_three_and_four_ranks_write_the_files_of_one() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fluid.toml");
    std::fs::write(&file, SCENARIO).unwrap();
    let f = file.to_str().unwrap();
    let one = dir.path().join("one");
    ok(
        &run(None, &["run", f, "--out", one.to_str().unwrap()]),
        "one rank",
    );
    let reference = contents(&one);
    assert!(reference.contains_key("fluid_000013.vti") && reference.contains_key("checkpoint.qsc"));
    for n in [2, 3, 4] {
        let out = dir.path().join(format!("r{n}"));
        let o = run(Some(n), &["run", f, "--out", out.to_str().unwrap()]);
        ok(&o, &format!("{n} ranks"));
        let log = std::fs::read_to_string(out.join("run.log")).unwrap();
        assert!(log.contains(&format!("on {n} ranks")), "{log}");
        assert_same(&contents(&out), &reference, &format!("{n} ranks"));
    }
}

#[test]
fn a_checkpoint_written_on_two_ranks_resumes_on_one_and_on_four() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fluid.toml");
    std::fs::write(&file, SCENARIO).unwrap();
    let f = file.to_str().unwrap();
    let one = dir.path().join("one");
    ok(
        &run(None, &["run", f, "--out", one.to_str().unwrap()]),
        "one rank",
    );
    let reference = contents(&one);
    for resume_on in [None, Some(4)] {
        let out = dir.path().join(format!("resumed_on_{resume_on:?}"));
        let o = run(Some(2), &["run", f, "--out", out.to_str().unwrap()]);
        ok(&o, "two ranks");
        // As if killed while writing the checkpoint of step 50: the one of step 25, written on
        // two ranks, is the newest left, with records and fields written past it.
        std::fs::remove_file(out.join("checkpoint.qsc")).unwrap();
        std::fs::rename(out.join("checkpoint.prev.qsc"), out.join("checkpoint.qsc")).unwrap();
        let o = run(resume_on, &["run", "--resume", out.to_str().unwrap()]);
        ok(&o, &format!("resumed on {resume_on:?} ranks"));
        assert_same(
            &contents(&out),
            &reference,
            &format!("written on 2 ranks, resumed on {resume_on:?}"),
        );
    }
}

#[test]
fn too_many_ranks_stop_every_rank_with_one_message() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("fluid.toml");
    std::fs::write(&file, SCENARIO).unwrap();
    let out = dir.path().join("r13");
    let o = run(
        Some(13),
        &[
            "run",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].contains("13 ranks cannot split 24 z-planes"),
        "{err}"
    );
}

/// The "grains checksum" of a `bench coupled` line.
fn checksum(o: &Output) -> String {
    let text = String::from_utf8_lossy(&o.stdout);
    text.split("grains checksum ")
        .nth(1)
        .and_then(|t| t.split_whitespace().next())
        .unwrap_or_else(|| panic!("no checksum in {text}"))
        .to_string()
}

#[test]
fn the_coupled_step_on_two_and_three_ranks_moves_the_grains_as_on_one() {
    // 200 settled grains saturated: one coupled step whole, then 10 fluid steps on z-slabs
    // with the grains replicated (sim::CoupledSlab).
    let args = ["bench", "coupled", "--steps", "10", "--particles", "200"];
    let one = run(None, &args);
    ok(&one, "one rank");
    for n in [2, 3] {
        let o = run(Some(n), &args);
        ok(&o, &format!("{n} ranks"));
        assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("{n} ranks")));
        assert_eq!(checksum(&o), checksum(&one), "{n} ranks");
    }
}

#[test]
fn a_coupled_run_on_two_ranks_writes_the_files_of_one() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("coupled.toml");
    std::fs::write(
        &file,
        include_str!("../../run/tests/fixtures/coupled_two_grains.toml"),
    )
    .unwrap();
    let f = file.to_str().unwrap();
    let one = dir.path().join("one");
    ok(
        &run(None, &["run", f, "--out", one.to_str().unwrap()]),
        "one rank",
    );
    let reference = contents(&one);
    assert!(reference.contains_key("grains.csv") && reference.contains_key("checkpoint.qsc"));
    let two = dir.path().join("two");
    let o = run(Some(2), &["run", f, "--out", two.to_str().unwrap()]);
    ok(&o, "two ranks");
    assert_same(&contents(&two), &reference, "coupled, 2 ranks");
}

#[test]
fn a_short_shaking_run_on_two_ranks_writes_the_files_of_one() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("shaking.toml");
    let text = concat!(
        "[run]\nsteps = 260\ncsv_every_steps = 30\nvtk_every_steps = 100\ncheckpoint_every_steps = 50\n",
        include_str!("../../run/tests/fixtures/small_shaking_column.toml")
    );
    std::fs::write(&file, text).unwrap();
    let f = file.to_str().unwrap();
    let one = dir.path().join("one");
    ok(
        &run(None, &["run", f, "--out", one.to_str().unwrap()]),
        "one rank",
    );
    // A checkpoint holds the resolved scenario, which names the folder's own deposit.csv: its
    // bytes differ between folders (the resume tests cover the checkpoints).
    let without_checkpoints = |dir: &Path| {
        let mut c = contents(dir);
        c.retain(|name, _| !name.starts_with("checkpoint"));
        c
    };
    let reference = without_checkpoints(&one);
    for name in ["deposit.csv", "layers.csv", "profiles.csv", "grains.csv"] {
        assert!(reference.contains_key(name), "{name} missing");
    }
    let two = dir.path().join("two");
    let o = run(Some(2), &["run", f, "--out", two.to_str().unwrap()]);
    ok(&o, "two ranks");
    assert_same(&without_checkpoints(&two), &reference, "shaking, 2 ranks");
}
