//! The backend registry: every device vguide can drive, how to find out whether it is
//! there ([`probe`]), and how a session opens it (`runtime`). `vguide devices` and
//! `vguide run` go through this table and carry no per-backend code.

use std::path::{Path, PathBuf};

use vguide_device::device::Workspace;
use vguide_vendor::{Backend as Vendor, VendorError, diagnose, forcedimension, openhaptics};

/// A device backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum BackendKind {
    /// The built-in simulated device (a point mass pushed by a scripted hand).
    Sim,
    /// OpenHaptics HD API (`libHD.so`): PHANToM Omni, 3D Systems Touch.
    OpenHaptics,
    /// Force Dimension DHD (`libdhd.so`): omega, sigma, delta, Novint Falcon.
    ForceDimension,
    /// A CRTK device over ROS 2 (DDS): a dVRK MTM, sawSensablePhantom's Omni.
    Crtk,
}

impl BackendKind {
    /// Every backend, in the order `vguide devices` lists them.
    pub const ALL: [BackendKind; 4] = [
        Self::Sim,
        Self::OpenHaptics,
        Self::ForceDimension,
        Self::Crtk,
    ];

    /// The name on the command line and in logs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sim => "sim",
            Self::OpenHaptics => "openhaptics",
            Self::ForceDimension => "forcedimension",
            Self::Crtk => "crtk",
        }
    }

    /// The backend of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }

    /// True for backends loaded from a vendor library at run time.
    pub fn loads_library(self) -> bool {
        self.vendor().is_some()
    }

    fn vendor(self) -> Option<Vendor> {
        match self {
            Self::Sim | Self::Crtk => None,
            Self::OpenHaptics => Some(Vendor::OpenHaptics),
            Self::ForceDimension => Some(Vendor::ForceDimension),
        }
    }
}

/// What probing a backend found.
#[derive(Debug, Clone, PartialEq)]
pub enum Probe {
    /// Built in: always there.
    BuiltIn,
    /// The vendor library is not installed.
    NotFound {
        /// Every place searched, with the loader's reason.
        searched: Vec<String>,
        /// What to install.
        hint: String,
    },
    /// The library is there but unusable (wrong library, missing functions).
    Unusable(String),
    /// Devices on a network (CRTK over DDS): one line each, or none seen.
    Network {
        /// The domain listened on.
        domain: u16,
        /// One line per device (namespace and state).
        devices: Vec<String>,
    },
    /// The library loaded.
    Found {
        /// The library file.
        library: PathBuf,
        /// How it was found (`--lib`, an environment variable, the loader path).
        found_by: String,
        /// One line per device that answered, or why none did and what to check.
        devices: Result<Vec<String>, (String, Vec<String>)>,
        /// The zero-force check, where asked for: a line saying how it went.
        check: Option<Result<String, String>>,
    },
}

/// A backend and what probing it found.
#[derive(Debug, Clone, PartialEq)]
pub struct BackendProbe {
    /// The backend.
    pub backend: BackendKind,
    /// What was found.
    pub probe: Probe,
}

fn mm(v: f64) -> String {
    if v.is_finite() {
        format!("{:.0}", v * 1e3)
    } else {
        "?".into()
    }
}

/// `[x, y, z] to [x, y, z] mm`, `?` where a bound is not reported.
pub fn workspace_mm(w: &Workspace) -> String {
    let corner = |p: &vguide_core::path::Point| format!("[{}, {}, {}]", mm(p.x), mm(p.y), mm(p.z));
    format!("{} to {} mm", corner(&w.min), corner(&w.max))
}

fn newtons(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2} N")
    } else {
        "not reported".into()
    }
}

fn missing(e: VendorError) -> Probe {
    match e {
        VendorError::LibraryNotFound { searched, hint, .. } => Probe::NotFound {
            searched,
            hint: hint.to_string(),
        },
        other => Probe::Unusable(other.to_string()),
    }
}

type Devices = Result<Vec<String>, (String, Vec<String>)>;

fn found(
    library: PathBuf,
    found_by: String,
    devices: Devices,
    check: Option<Result<String, String>>,
) -> Probe {
    Probe::Found {
        library,
        found_by,
        devices,
        check,
    }
}

fn probe_openhaptics(lib: Option<&Path>, check_s: Option<f64>) -> Probe {
    let p = match openhaptics::probe(lib, check_s) {
        Ok(p) => p,
        Err(e) => return missing(e),
    };
    let devices = match &p.device {
        Ok(d) => {
            let c = &d.capabilities;
            Ok(vec![format!(
                "device: {}, serial {}, nominal max force {} (continuous {}), workspace {}, servo rate {:.0} Hz",
                c.model,
                if d.serial.is_empty() { "?" } else { &d.serial },
                newtons(c.nominal_max_force_n),
                newtons(c.continuous_max_force_n),
                workspace_mm(&c.workspace),
                c.nominal_rate_hz
            )])
        }
        Err(e) => Err((e.clone(), diagnose::openhaptics())),
    };
    let check = p.check.map(|r| {
        r.map(|(frames, rate)| format!(
            "{:.1} s of zero-force servo in the HD scheduler: {frames} frames, achieved {rate:.1} Hz",
            check_s.unwrap_or(0.0)
        ))
    });
    found(p.library, p.found_by, devices, check)
}

fn probe_forcedimension(lib: Option<&Path>, check_s: Option<f64>) -> Probe {
    let p = match forcedimension::probe(lib, check_s) {
        Ok(p) => p,
        Err(e) => return missing(e),
    };
    let devices = match &p.devices {
        Ok(devices) => Ok(devices
            .iter()
            .map(|d| {
                let c = &d.capabilities;
                format!(
                    "device {}: {} (type {}), nominal max force {}, workspace {} ({}), servo rate {:.0} Hz (vguide's loop)",
                    d.id,
                    d.name,
                    d.system_type,
                    newtons(c.nominal_max_force_n),
                    workspace_mm(&c.workspace),
                    d.ratings_source,
                    c.nominal_rate_hz
                )
            })
            .collect()),
        Err(e) => Err((e.clone(), diagnose::usb())),
    };
    let check = p.check.map(|r| {
        r.map(|(ticks, rate, com)| format!(
            "{:.1} s of zero-force servo on device 0: {ticks} ticks, achieved {rate:.1} Hz (SDK reports {com:.0} Hz)",
            check_s.unwrap_or(0.0)
        ))
    });
    found(p.library, p.found_by, devices, check)
}

/// How long `vguide devices` listens for CRTK devices, s.
pub const CRTK_LISTEN_S: f64 = 1.5;

fn probe_crtk(domain: u16) -> Probe {
    let listen = std::time::Duration::from_secs_f64(CRTK_LISTEN_S);
    match vguide_crtk::discover::discover(domain, listen) {
        Ok(found) => Probe::Network {
            domain,
            devices: found
                .iter()
                .map(|d| {
                    let state = d.state.as_ref().map_or(
                        "state not heard (operating_state may be published on change only)"
                            .to_string(),
                        |s| format!("{} (homed: {})", s.state, s.homed),
                    );
                    format!(
                        "{}: {state} (vguide run --device crtk --namespace {})",
                        d.namespace, d.namespace
                    )
                })
                .collect(),
        },
        Err(e) => Probe::Unusable(e.to_string()),
    }
}

/// Probes one backend; `lib` is its library where given, `check_s` the length of a
/// zero-force servo check on each device found, `domain` the DDS domain for CRTK.
pub fn probe(
    backend: BackendKind,
    lib: Option<&Path>,
    check_s: Option<f64>,
    domain: u16,
) -> BackendProbe {
    let probe = match backend {
        BackendKind::Sim => Probe::BuiltIn,
        BackendKind::Crtk => probe_crtk(domain),
        BackendKind::OpenHaptics => probe_openhaptics(lib, check_s),
        BackendKind::ForceDimension => probe_forcedimension(lib, check_s),
    };
    BackendProbe { backend, probe }
}

impl BackendProbe {
    /// The lines `vguide devices` prints for it.
    pub fn lines(&self) -> Vec<String> {
        let name = self.backend.name();
        match &self.probe {
            Probe::BuiltIn => vec![format!("{name}: built in (vguide run --device {name})")],
            Probe::NotFound { searched, hint } => vec![
                format!("{name}: library not found"),
                format!("  searched: {}", searched.join("; ")),
                format!("  to install: {hint}"),
            ],
            Probe::Unusable(why) => vec![format!("{name}: {why}")],
            Probe::Network { domain, devices } if devices.is_empty() => vec![format!(
                "{name}: no CRTK device seen on DDS domain {domain} in {CRTK_LISTEN_S} s (is its ROS 2 node running? ROS_DOMAIN_ID / --domain must match)"
            )],
            Probe::Network { domain, devices } => {
                let mut out = vec![format!("{name}: on DDS domain {domain}:")];
                out.extend(devices.iter().map(|l| format!("  {l}")));
                out
            }
            Probe::Found {
                library,
                found_by,
                devices,
                check,
            } => {
                let mut out = vec![format!(
                    "{name}: library {} (found by {found_by})",
                    library.display()
                )];
                match devices {
                    Ok(lines) => out.extend(lines.iter().map(|l| format!("  {l}"))),
                    Err((why, hints)) => {
                        out.push(format!("  no device answered: {why}"));
                        out.extend(hints.iter().map(|l| format!("  {l}")));
                    }
                }
                match check {
                    Some(Ok(line)) => out.push(format!("  check: {line}")),
                    Some(Err(e)) => out.push(format!("  check failed: {e}")),
                    None => {}
                }
                out
            }
        }
    }

    /// True when a vendor library was found.
    pub fn library_found(&self) -> bool {
        matches!(self.probe, Probe::Found { .. })
    }
}
