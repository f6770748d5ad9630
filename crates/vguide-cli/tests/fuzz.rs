//! Mutation fuzzing of every parser and loader, in process, on stable Rust: scenario TOML,
//! demonstration CSV, guide JSON, the MCAP log reader and the HD error decoding. Each
//! target starts from its seed corpus in `tests/fuzz/<target>/` and applies random byte
//! mutations (flips, interesting values, insertions, deletions, duplications, truncation)
//! from a seeded stream, for a bounded time per target (`VGUIDE_FUZZ_SECONDS`, default 20).
//! Every input must give `Ok` or a clean error: no panic, no input that takes more than
//! 2 s, and no single allocation over 1 GiB (this binary's allocator refuses one, which
//! aborts the test).
//!
//! The inputs the mutations reach and the time spent are printed, for docs/testing.md.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Refuses any single allocation over 1 GiB: a parser sized by untrusted input fails here.
struct Bounded;
unsafe impl GlobalAlloc for Bounded {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > 1 << 30 {
            return std::ptr::null_mut();
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}
#[global_allocator]
static GLOBAL: Bounded = Bounded;

fn corpus(target: &str) -> Vec<Vec<u8>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let seeds: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).unwrap()).collect();
    assert!(!seeds.is_empty(), "{target}: empty corpus");
    seeds
}

const INTERESTING: &[&[u8]] = &[
    b"0",
    b"-1",
    b"1e308",
    b"-1e308",
    b"nan",
    b"inf",
    b"-inf",
    b"1e-320",
    b"\"",
    b"[",
    b"]",
    b"{",
    b"}",
    b",",
    b"\n",
    b"=",
    b"\x00",
    b"\xff",
    b"18446744073709551616",
    b"1e400",
];

/// One to eight random mutations of `seed`.
fn mutate(seed: &[u8], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..rng.random_range(1..=8) {
        let n = v.len().max(1);
        let at = rng.random_range(0..n).min(v.len());
        match rng.random_range(0..6) {
            0 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] ^= 1 << rng.random_range(0..8);
            }
            1 => {
                let token = INTERESTING[rng.random_range(0..INTERESTING.len())];
                let end = (at + rng.random_range(0..4)).min(v.len());
                v.splice(at..end, token.iter().copied());
            }
            2 => {
                let bytes: Vec<u8> = (0..rng.random_range(1..16)).map(|_| rng.random()).collect();
                v.splice(at..at, bytes);
            }
            3 => {
                let end = (at + rng.random_range(1..64)).min(v.len());
                v.drain(at..end);
            }
            4 if !v.is_empty() => {
                let end = (at + rng.random_range(1..256)).min(v.len());
                let copy = v[at..end].to_vec();
                v.splice(at..at, copy);
            }
            _ => v.truncate(at),
        }
    }
    v
}

/// The input under test and when it started, for the hang watchdog.
type Current = std::sync::Arc<std::sync::Mutex<Option<(Instant, Vec<u8>)>>>;

/// A thread that ends the whole test binary, showing the input, if one input runs for
/// more than 5 s: a hang fails the run instead of stalling CI.
fn hang_watchdog(target: &'static str, current: Current) {
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(Duration::from_millis(100));
            let Ok(guard) = current.lock() else { return };
            if let Some((began, input)) = guard.as_ref() {
                if began.elapsed() > Duration::from_secs(5) {
                    let shown = String::from_utf8_lossy(&input[..input.len().min(2000)]);
                    eprintln!("fuzz {target}: an input has run for over 5 s (a hang): {shown:?}");
                    std::process::exit(1);
                }
            }
        }
    });
}

/// Runs `parse` on mutated corpus inputs for the time budget; returns (inputs, ok, errors).
fn fuzz(target: &'static str, parse: impl Fn(&[u8]) -> bool) -> (u64, u64, u64) {
    let current: Current = Default::default();
    hang_watchdog(target, current.clone());
    let seeds = corpus(target);
    let seconds: f64 = std::env::var("VGUIDE_FUZZ_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20.0);
    let budget = Duration::from_secs_f64(seconds);
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed ^ target.len() as u64);
    let start = Instant::now();
    let (mut runs, mut ok) = (0u64, 0u64);
    // The seeds themselves first: they must all parse.
    for seed in &seeds {
        assert!(parse(seed), "{target}: a seed of the corpus does not parse");
    }
    while start.elapsed() < budget {
        let input = mutate(&seeds[rng.random_range(0..seeds.len())], &mut rng);
        let began = Instant::now();
        if let Ok(mut c) = current.lock() {
            *c = Some((began, input.clone()));
        }
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| parse(&input)));
        let took = began.elapsed();
        if let Ok(mut c) = current.lock() {
            *c = None;
        }
        let shown = String::from_utf8_lossy(&input[..input.len().min(400)]).into_owned();
        let accepted = result.unwrap_or_else(|_| panic!("{target}: panicked on {shown:?}"));
        assert!(
            took < Duration::from_secs(2),
            "{target}: {took:?} on {shown:?}"
        );
        runs += 1;
        ok += u64::from(accepted);
    }
    println!(
        "fuzz {target}: {} seeds, {runs} inputs in {:.1} s CPU budget, {ok} accepted, {} refused with an error",
        seeds.len(),
        start.elapsed().as_secs_f64(),
        runs - ok
    );
    (runs, ok, runs - ok)
}

/// A refusal must say something.
fn refused(e: &dyn std::fmt::Display) -> bool {
    assert!(!e.to_string().is_empty(), "an error without a message");
    false
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vguide-fuzz-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn scenario_toml() {
    let origin = Path::new("fuzz.toml");
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let (runs, _, errors) = fuzz("scenario", |bytes| {
        let Ok(text) = std::str::from_utf8(bytes) else {
            return false;
        };
        match vguide_sim::ScenarioConfig::from_toml_str(text, origin, &base) {
            // Building validates every table; a valid one must also run a few ticks.
            Ok(config) => match config.build() {
                Ok(mut scenario) => {
                    scenario.ticks = scenario.ticks.min(50);
                    scenario.run(|r| assert!(r.fcm.iter().all(|f| f.is_finite())));
                    true
                }
                Err(e) => refused(&e),
            },
            Err(e) => refused(&e),
        }
    });
    assert!(runs > 100 && errors > 0, "{runs} {errors}");
}

#[test]
fn demonstration_csv() {
    let origin = Path::new("fuzz.csv");
    let options = vguide_demo::ImportOptions::default();
    let (runs, _, errors) =
        fuzz(
            "demonstration",
            |bytes| match vguide_demo::import::read_demonstration_from(
                bytes,
                origin,
                vguide_demo::Units::Metres,
            ) {
                Ok(demo) => vguide_demo::import::build_guide(&demo, &options).is_ok(),
                Err(e) => refused(&e),
            },
        );
    assert!(runs > 20 && errors > 0, "{runs} {errors}");
}

#[test]
fn guide_json() {
    let origin = Path::new("fuzz.json");
    let (runs, _, errors) = fuzz("guide", |bytes| {
        let Ok(text) = std::str::from_utf8(bytes) else {
            return false;
        };
        match vguide_demo::Guide::from_json(text, origin) {
            // A guide that loads must also make a field.
            Ok(g) => g.to_field_parts(0.2).is_ok(),
            Err(e) => refused(&e),
        }
    });
    assert!(runs > 20 && errors > 0, "{runs} {errors}");
}

#[test]
fn mcap_log_reader() {
    let dir = scratch("mcap");
    let file = dir.join("input.mcap");
    let (runs, _, _) = fuzz("mcap", |bytes| {
        std::fs::write(&file, bytes).unwrap();
        match vguide_log::summarise(&file) {
            Ok(s) => {
                let _ = vguide_log::records(&file);
                s.state_messages <= 1_000_000
            }
            Err(e) => refused(&e),
        }
    });
    assert!(runs > 20, "{runs}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn hd_error_decoding() {
    use vguide_device::device::DeviceError;
    use vguide_vendor::openhaptics::{HdError, error_kind, error_name};
    // Every 16-bit code, then random 32-bit ones with random internal codes.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let random: Vec<u32> = (0..100_000).map(|_| rng.random()).collect();
    let codes = (0..=0xFFFFu32).chain(random);
    let mut named = 0;
    for code in codes {
        let name = error_name(code);
        assert!(!name.is_empty());
        let _ = error_kind(code);
        let e = HdError {
            code,
            internal: rng.random(),
        };
        assert!(e.to_string().contains(name));
        assert_eq!(e.code(), name);
        named += usize::from(name.starts_with("HD_"));
    }
    println!("fuzz hd_error_decoding: 165536 codes decoded, {named} with an HD_ name");
    assert!(named > 10);
}
