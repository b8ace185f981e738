//! The corpus of bad inputs in `tests/bad_inputs/`: each case exits with
//! its code and message, none panics, none writes a file, nothing reaches
//! stdout.

use std::path::Path;

use serde::Deserialize;

#[derive(Deserialize)]
struct Manifest {
    case: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    args: Vec<String>,
    message: String,
    #[serde(default = "input_error")]
    exit: i32,
}

fn input_error() -> i32 {
    2
}

#[test]
fn every_bad_input_is_refused_clearly() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs");
    let manifest: Manifest =
        toml::from_str(&std::fs::read_to_string(dir.join("cases.toml")).unwrap()).unwrap();
    assert!(
        manifest.case.len() >= 30,
        "the corpus has {} cases",
        manifest.case.len()
    );
    let files_before = std::fs::read_dir(&dir).unwrap().count();
    let work = tempfile::tempdir().unwrap();
    for case in &manifest.case {
        let args: Vec<String> = case
            .args
            .iter()
            .map(|a| a.replace("{dir}", dir.to_str().unwrap()))
            .collect();
        let out = assert_cmd::Command::cargo_bin("seisig")
            .unwrap()
            .current_dir(work.path())
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(case.exit), "{args:?}\n{err}");
        assert!(
            err.contains(&case.message),
            "{args:?}: expected {:?} in\n{err}",
            case.message
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(
            out.stdout.is_empty(),
            "{args:?}: stdout {:?}",
            String::from_utf8_lossy(&out.stdout)
        );
        // The one-line summary comes first.
        assert!(
            err.lines()
                .next()
                .is_some_and(|l| l.starts_with("seisig: error: ") || l.starts_with("error: ")),
            "{err}"
        );
    }
    assert_eq!(
        std::fs::read_dir(work.path()).unwrap().count(),
        0,
        "a refused run wrote a file"
    );
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        files_before,
        "a refused run wrote into the corpus"
    );
}
