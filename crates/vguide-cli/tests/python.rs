//! The Python package's pytest suite (crates/vguide-py/tests), run from the venv that
//! `.ci/run` installs it into the README's way, against this build's `vguide` binary.

use std::path::Path;
use std::process::Command;

#[test]
fn the_python_package_passes_its_pytest_suite() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let python = repo.join("target/py-venv/bin/python");
    assert!(
        python.is_file(),
        "{} is missing: run .ci/run once, or: python3 -m venv target/py-venv && \
         target/py-venv/bin/pip install ./crates/vguide-py pytest 'dask[distributed]' ray",
        python.display()
    );
    let out = Command::new(&python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(repo.join("crates/vguide-py/tests"))
        .env("VGUIDE_BIN", env!("CARGO_BIN_EXE_vguide"))
        .current_dir(&repo)
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    println!("{text}");
    assert!(out.status.success(), "pytest failed:\n{text}");
    assert!(
        text.contains(" passed") && !text.contains("skipped"),
        "every Python test ran: {text}"
    );
}
