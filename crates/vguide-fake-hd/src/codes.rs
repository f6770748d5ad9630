//! The HD API's codes as OpenHaptics' headers define them: errors, parameters,
//! capabilities, and the fake's own code for injected NaN positions.

pub(crate) const HD_SUCCESS: u32 = 0;
pub(crate) const HD_INVALID_ENUM: u32 = 0x0100;
pub(crate) const HD_INVALID_VALUE: u32 = 0x0101;
pub(crate) const HD_BAD_HANDLE: u32 = 0x0104;
pub(crate) const HD_WARM_MOTORS: u32 = 0x0200;
pub(crate) const HD_EXCEEDED_MAX_FORCE: u32 = 0x0201;
pub(crate) const HD_EXCEEDED_MAX_FORCE_IMPULSE: u32 = 0x0202;
pub(crate) const HD_EXCEEDED_MAX_VELOCITY: u32 = 0x0203;
pub(crate) const HD_FORCE_ERROR: u32 = 0x0204;
pub(crate) const HD_DEVICE_FAULT: u32 = 0x0300;
pub(crate) const HD_DEVICE_ALREADY_INITIATED: u32 = 0x0301;
pub(crate) const HD_COMM_ERROR: u32 = 0x0302;
pub(crate) const HD_COMM_CONFIG_ERROR: u32 = 0x0303;
pub(crate) const HD_TIMER_ERROR: u32 = 0x0304;
pub(crate) const HD_ILLEGAL_BEGIN: u32 = 0x0400;
pub(crate) const HD_ILLEGAL_END: u32 = 0x0401;
pub(crate) const HD_FRAME_ERROR: u32 = 0x0402;

pub(crate) const HD_INVALID_HANDLE: u32 = 0xFFFF_FFFF;
/// Not an HD code: the injected "position reads NaN from now on".
pub(crate) const FAKE_NAN_POSITION: u32 = 0xFFFF_0001;
pub(crate) const HD_CALLBACK_DONE: u32 = 0;

pub(crate) const HD_CURRENT_BUTTONS: u32 = 0x2000;
pub(crate) const HD_CURRENT_POSITION: u32 = 0x2050;
pub(crate) const HD_CURRENT_VELOCITY: u32 = 0x2051;
pub(crate) const HD_CURRENT_FORCE: u32 = 0x2700;
pub(crate) const HD_UPDATE_RATE: u32 = 0x2600;
pub(crate) const HD_INSTANTANEOUS_UPDATE_RATE: u32 = 0x2601;
pub(crate) const HD_NOMINAL_MAX_FORCE: u32 = 0x2603;
pub(crate) const HD_NOMINAL_MAX_CONTINUOUS_FORCE: u32 = 0x2604;
pub(crate) const HD_MAX_WORKSPACE_DIMENSIONS: u32 = 0x2550;
pub(crate) const HD_USABLE_WORKSPACE_DIMENSIONS: u32 = 0x2551;
pub(crate) const HD_DEVICE_MODEL_TYPE: u32 = 0x2501;
pub(crate) const HD_DEVICE_SERIAL_NUMBER: u32 = 0x2504;
pub(crate) const HD_FORCE_OUTPUT: u32 = 0x4000;

/// An error code by its name in `VGUIDE_FAKE_HD_FAULT`.
pub(crate) fn code_by_name(name: &str) -> Option<u32> {
    Some(match name {
        "HD_WARM_MOTORS" => HD_WARM_MOTORS,
        "HD_EXCEEDED_MAX_FORCE" => HD_EXCEEDED_MAX_FORCE,
        "HD_EXCEEDED_MAX_FORCE_IMPULSE" => HD_EXCEEDED_MAX_FORCE_IMPULSE,
        "HD_EXCEEDED_MAX_VELOCITY" => HD_EXCEEDED_MAX_VELOCITY,
        "HD_FORCE_ERROR" => HD_FORCE_ERROR,
        "HD_DEVICE_FAULT" => HD_DEVICE_FAULT,
        "HD_COMM_ERROR" => HD_COMM_ERROR,
        "HD_COMM_CONFIG_ERROR" => HD_COMM_CONFIG_ERROR,
        "HD_TIMER_ERROR" => HD_TIMER_ERROR,
        "NAN_POSITION" => FAKE_NAN_POSITION,
        _ => return None,
    })
}
