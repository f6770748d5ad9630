//! HD error codes: their names and how serious each is.

use vguide_device::device::{DeviceError, ErrorKind};

use super::*;

/// The HD error constant's name.
pub fn error_name(code: u32) -> &'static str {
    match code {
        0x0000 => "HD_SUCCESS",
        0x0100 => "HD_INVALID_ENUM",
        0x0101 => "HD_INVALID_VALUE",
        0x0102 => "HD_INVALID_OPERATION",
        0x0103 => "HD_INVALID_INPUT_TYPE",
        0x0104 => "HD_BAD_HANDLE",
        0x0200 => "HD_WARM_MOTORS",
        0x0201 => "HD_EXCEEDED_MAX_FORCE",
        0x0202 => "HD_EXCEEDED_MAX_FORCE_IMPULSE",
        0x0203 => "HD_EXCEEDED_MAX_VELOCITY",
        0x0204 => "HD_FORCE_ERROR",
        0x0300 => "HD_DEVICE_FAULT",
        0x0301 => "HD_DEVICE_ALREADY_INITIATED",
        0x0302 => "HD_COMM_ERROR",
        0x0303 => "HD_COMM_CONFIG_ERROR",
        0x0304 => "HD_TIMER_ERROR",
        0x0400 => "HD_ILLEGAL_BEGIN",
        0x0401 => "HD_ILLEGAL_END",
        0x0402 => "HD_FRAME_ERROR",
        0x0500 => "HD_INVALID_PRIORITY",
        0x0501 => "HD_SCHEDULER_FULL",
        0x0600 => "HD_INVALID_LICENSE",
        _ => "HD_UNKNOWN_ERROR",
    }
}

/// How serious an HD error is. Exceeded force, impulse and velocity are recoverable (the
/// driver clipped or warned; client practice carries on); everything else is fatal.
pub fn error_kind(code: u32) -> ErrorKind {
    match code {
        0x0201..=0x0203 => ErrorKind::Recoverable,
        0x0200 | 0x0204 | 0x0300..=0x0304 | 0x0400..=0x0402 | 0x0500 | 0x0501 | 0x0600 => {
            ErrorKind::Fatal
        }
        _ => ErrorKind::Other,
    }
}

/// An error from the HD API. Allocation-free, so it can be made inside the servo tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HdError {
    /// The HD error code.
    pub code: u32,
    /// The driver's internal code.
    pub internal: i32,
}

impl HdError {
    pub(super) fn from_info(i: HdErrorInfo) -> Self {
        Self {
            code: i.error_code,
            internal: i.internal_error_code,
        }
    }
}

impl std::fmt::Display for HdError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} (0x{:04X}, internal {})",
            error_name(self.code),
            self.code,
            self.internal
        )
    }
}

impl std::error::Error for HdError {}

impl DeviceError for HdError {
    fn kind(&self) -> ErrorKind {
        error_kind(self.code)
    }
    fn code(&self) -> &'static str {
        error_name(self.code)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_info_has_the_c_layout() {
        // { HDerror errorCode; int internalErrorCode; HHD hHD; }: 12 bytes, returned by value.
        assert_eq!(std::mem::size_of::<HdErrorInfo>(), 12);
        assert_eq!(std::mem::align_of::<HdErrorInfo>(), 4);
    }

    #[test]
    fn every_documented_code_has_its_header_name() {
        // The OpenHaptics HD error constants, in the order of the HD header.
        let header: [(u32, &str); 22] = [
            (0x0000, "HD_SUCCESS"),
            (0x0100, "HD_INVALID_ENUM"),
            (0x0101, "HD_INVALID_VALUE"),
            (0x0102, "HD_INVALID_OPERATION"),
            (0x0103, "HD_INVALID_INPUT_TYPE"),
            (0x0104, "HD_BAD_HANDLE"),
            (0x0200, "HD_WARM_MOTORS"),
            (0x0201, "HD_EXCEEDED_MAX_FORCE"),
            (0x0202, "HD_EXCEEDED_MAX_FORCE_IMPULSE"),
            (0x0203, "HD_EXCEEDED_MAX_VELOCITY"),
            (0x0204, "HD_FORCE_ERROR"),
            (0x0300, "HD_DEVICE_FAULT"),
            (0x0301, "HD_DEVICE_ALREADY_INITIATED"),
            (0x0302, "HD_COMM_ERROR"),
            (0x0303, "HD_COMM_CONFIG_ERROR"),
            (0x0304, "HD_TIMER_ERROR"),
            (0x0400, "HD_ILLEGAL_BEGIN"),
            (0x0401, "HD_ILLEGAL_END"),
            (0x0402, "HD_FRAME_ERROR"),
            (0x0500, "HD_INVALID_PRIORITY"),
            (0x0501, "HD_SCHEDULER_FULL"),
            (0x0600, "HD_INVALID_LICENSE"),
        ];
        for (code, name) in header {
            assert_eq!(error_name(code), name, "{code:#06x}");
        }
        assert_eq!(error_name(0x0700), "HD_UNKNOWN_ERROR");
    }

    #[test]
    fn error_classes_follow_client_practice() {
        // Recoverable: exceeded force, impulse, velocity. Fatal: warm motors, force error,
        // device/comm/timer faults, frame errors, scheduler and licence errors.
        for code in [0x0201, 0x0202, 0x0203] {
            assert_eq!(error_kind(code), ErrorKind::Recoverable, "{code:#06x}");
        }
        for code in [
            0x0200, 0x0204, 0x0300, 0x0301, 0x0302, 0x0303, 0x0304, 0x0400, 0x0401, 0x0402, 0x0500,
            0x0501, 0x0600,
        ] {
            assert_eq!(error_kind(code), ErrorKind::Fatal, "{code:#06x}");
        }
        // Usage errors (invalid enum, bad handle) are "other": the supervisor treats them as
        // fatal too.
        assert_eq!(error_kind(0x0100), ErrorKind::Other);
        assert_eq!(error_name(0x0302), "HD_COMM_ERROR");
        assert_eq!(error_name(0x0200), "HD_WARM_MOTORS");
        let e = HdError {
            code: 0x0203,
            internal: 7,
        };
        assert_eq!(
            e.to_string(),
            "HD_EXCEEDED_MAX_VELOCITY (0x0203, internal 7)"
        );
        assert_eq!(DeviceError::code(&e), "HD_EXCEEDED_MAX_VELOCITY");
        assert_eq!(DeviceError::kind(&e), ErrorKind::Recoverable);
        let fatal = HdError {
            code: 0x0302,
            internal: 0,
        };
        assert_eq!(DeviceError::kind(&fatal), ErrorKind::Fatal);
    }

    #[test]
    fn an_error_info_becomes_an_error_with_both_codes() {
        let e = HdError::from_info(HdErrorInfo {
            error_code: 0x0304,
            internal_error_code: -42,
            h_hd: 3,
        });
        assert_eq!(
            e,
            HdError {
                code: 0x0304,
                internal: -42
            }
        );
        assert_eq!(e.to_string(), "HD_TIMER_ERROR (0x0304, internal -42)");
    }

    #[test]
    fn the_class_ranges_end_where_the_header_does() {
        // Codes next to the ranges' ends belong to no class.
        for code in [
            0x01FF, 0x0205, 0x0305, 0x03FF, 0x0403, 0x0502, 0x0601, 0xFFFF,
        ] {
            assert_eq!(error_kind(code), ErrorKind::Other, "{code:#06x}");
        }
    }
}
