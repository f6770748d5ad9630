//! Opening each backend of the registry into the parts a session starts from: the device,
//! the controller, and what the runtime should know (a hand-force cell, a pointer cell,
//! lines for the user).

use std::sync::Arc;
use std::time::Duration;

use vguide_crtk::CrtkDevice;
use vguide_device::clock::MonotonicClock;
use vguide_device::probe::VectorCell;
use vguide_sim::realtime::SimulatedDevice;
use vguide_vendor::forcedimension::{DhdApi, DhdDevice};
use vguide_vendor::openhaptics::{HdApi, HdDevice};

use crate::config::SessionConfig;
use crate::error::SessionError;

pub(crate) fn spin_clock() -> MonotonicClock {
    MonotonicClock {
        spin: Duration::from_micros(50),
    }
}

/// The parts a session starts from, for a device of type `D`.
pub(crate) struct Parts<D> {
    pub(crate) device: D,
    pub(crate) controller: vguide_core::controller::Controller,
    pub(crate) hand_force: Option<Arc<vguide_device::probe::ForceCell>>,
    pub(crate) pointer: Option<Arc<VectorCell>>,
    pub(crate) notes: Vec<String>,
}

pub(crate) fn open_sim(
    config: &SessionConfig,
) -> Result<Parts<SimulatedDevice<MonotonicClock>>, SessionError> {
    let scenario = build(config)?;
    let path = scenario.controller.field().path().clone();
    let device = SimulatedDevice::new(
        scenario.device,
        scenario.input,
        path,
        spin_clock(),
        config.scenario.device.max_force,
    )
    .with_weight(scenario.weight);
    Ok(Parts {
        hand_force: Some(device.hand_force()),
        pointer: device.pointer(),
        device,
        controller: scenario.controller,
        notes: Vec::new(),
    })
}

pub(crate) fn open_hd(config: &SessionConfig) -> Result<Parts<HdDevice>, SessionError> {
    let controller = build_controller(config)?;
    let api = HdApi::load(config.lib.as_deref())?;
    let note = format!(
        "openhaptics: {} (found by {})",
        api.path.display(),
        api.found_by
    );
    Ok(Parts {
        device: HdDevice::open(api, None)?,
        controller,
        hand_force: None,
        pointer: None,
        notes: vec![note],
    })
}

pub(crate) fn open_dhd(config: &SessionConfig) -> Result<Parts<DhdDevice>, SessionError> {
    let controller = build_controller(config)?;
    let api = DhdApi::load(config.lib.as_deref())?;
    let mut notes = vec![format!(
        "forcedimension: {} (found by {})",
        api.path.display(),
        api.found_by
    )];
    // The firmware watchdog cuts force if vguide stops commanding it for 4 periods.
    let device = DhdDevice::open(api, 0, Some(4.0 / config.rate_hz))?;
    let info = device.info();
    notes.push(format!(
        "forcedimension: {} (type {}); ratings: {}; firmware watchdog: {}",
        info.name,
        info.system_type,
        info.ratings_source,
        info.watchdog_s
            .map_or("not available in this SDK".to_string(), |w| format!(
                "{:.2} ms",
                w * 1e3
            ))
    ));
    Ok(Parts {
        device,
        controller,
        hand_force: None,
        pointer: None,
        notes,
    })
}

pub(crate) fn open_crtk(config: &SessionConfig) -> Result<Parts<CrtkDevice>, SessionError> {
    let controller = build_controller(config)?;
    let c = &config.crtk;
    let note = format!(
        "crtk: {} on DDS domain {} ({}, depth {}); watchdog {} ms on measured_cp",
        c.namespace(),
        c.domain_id(),
        c.reliability().name(),
        c.depth(),
        config.safety.watchdog_ms
    );
    Ok(Parts {
        device: CrtkDevice::connect(c)?,
        controller,
        hand_force: None,
        pointer: None,
        notes: vec![note],
    })
}

/// The simulated world of a session: its slave is left out, for [`open_slave`] builds it
/// at the session's period (and a CRTK slave is no part of a simulation).
pub(crate) fn build(config: &SessionConfig) -> Result<vguide_sim::Scenario, SessionError> {
    let mut scenario = config.scenario.clone();
    scenario.slave = None;
    scenario.build().map_err(|source| SessionError::Scenario {
        origin: config.origin.clone(),
        source,
    })
}

/// The controller alone, for a real device: no simulated device is built.
pub(crate) fn build_controller(
    config: &SessionConfig,
) -> Result<vguide_core::controller::Controller, SessionError> {
    config
        .scenario
        .build_controller()
        .map_err(|source| SessionError::Scenario {
            origin: config.origin.clone(),
            source,
        })
}

/// The slave of `[slave]`, if any, for the session's period: the simulated arm, or a
/// CRTK arm connected now (its limits checked against where it is).
pub(crate) fn open_slave(
    config: &SessionConfig,
) -> Result<Option<Box<dyn vguide_device::slave::SlaveLink>>, SessionError> {
    let Some(table) = &config.scenario.slave else {
        return Ok(None);
    };
    let dt = 1.0 / config.rate_hz;
    let in_scenario = |source| SessionError::Scenario {
        origin: config.origin.clone(),
        source,
    };
    let Some(crtk) = &config.slave_crtk else {
        return Ok(Some(Box::new(table.build(dt).map_err(in_scenario)?)));
    };
    let spec = table.crtk(dt).map_err(in_scenario)?;
    let slave =
        vguide_crtk::slave::CrtkSlave::connect(crtk, spec.coupling, spec.command, spec.limits)?;
    Ok(Some(Box::new(slave)))
}
