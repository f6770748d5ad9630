//! The writer holds its log exclusively: a second writer on the same path is refused and the
//! first session's log comes out whole.

use vguide_device::record::TickRecord;
use vguide_device::servo::LogEvent;
use vguide_log::{LogError, LogHeader, spawn_writer};

#[test]
fn a_second_session_on_the_same_log_is_refused_and_the_first_log_survives() {
    let dir = std::env::temp_dir().join(format!("vguide-log-lock-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("shared.mcap");
    let (mut tx, rx) = rtrb::RingBuffer::new(4096);
    let first = spawn_writer(&path, rx, LogHeader::default()).unwrap();
    let (_tx2, rx2) = rtrb::RingBuffer::new(16);
    match spawn_writer(&path, rx2, LogHeader::default()) {
        Err(LogError::InUse { path: p }) => assert_eq!(p, path),
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("a second writer opened a log in use"),
    }
    for k in 0..1000 {
        let record = TickRecord {
            t: k as f64 * 1e-3,
            saturated: false,
            fault: false,
            ..TickRecord::default()
        };
        tx.push(LogEvent::Tick(record)).unwrap();
    }
    first.finish().unwrap();
    let records = vguide_log::records(&path).unwrap();
    assert_eq!(
        records.len(),
        1000,
        "every state of the first session is readable"
    );
    assert!(!vguide_log::summarise(&path).unwrap().truncated);
    // Once the first writer has closed, the path can be used again.
    let (_tx3, rx3) = rtrb::RingBuffer::new(16);
    spawn_writer(&path, rx3, LogHeader::default())
        .unwrap()
        .finish()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_flipped_byte_is_reported_as_damage_not_as_fewer_states() {
    let dir = std::env::temp_dir().join(format!("vguide-log-flip-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("whole.mcap");
    let (mut tx, rx) = rtrb::RingBuffer::new(8192);
    let writer = spawn_writer(&path, rx, LogHeader::default()).unwrap();
    for k in 0..5000 {
        let record = TickRecord {
            t: k as f64 * 1e-3,
            s: k as f64 * 1e-4,
            saturated: false,
            fault: false,
            ..TickRecord::default()
        };
        tx.push(LogEvent::Tick(record)).unwrap();
    }
    writer.finish().unwrap();
    let whole = vguide_log::summarise(&path).unwrap();
    assert_eq!(
        (whole.state_messages, whole.truncated, whole.damaged.clone()),
        (5000, false, None)
    );
    let mut bytes = std::fs::read(&path).unwrap();
    // Flip a byte in the middle of the file's middle chunk's compressed records (a flip in
    // an index between chunks is harmless: every message still reads).
    let at = middle_of_middle_chunk(&bytes);
    bytes[at] ^= 0x5a;
    let flipped = dir.join("flipped.mcap");
    std::fs::write(&flipped, &bytes).unwrap();
    let s = vguide_log::summarise(&flipped).unwrap();
    assert!(
        s.damaged.is_some(),
        "a flipped byte must be reported: {s:?}"
    );
    assert!(!s.truncated);
    assert!(s.state_messages < 5000);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The offset of the middle byte of the middle Chunk record's payload, found by walking the
/// file's records (MCAP: an 8-byte magic, then opcode u8, length u64 LE, content).
fn middle_of_middle_chunk(bytes: &[u8]) -> usize {
    const CHUNK: u8 = 0x06;
    let mut chunks = Vec::new();
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let op = bytes[at];
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if op == CHUNK {
            chunks.push((at + 9, len));
        }
        if op == 0x0F {
            break; // the footer
        }
        at += 9 + len;
    }
    assert!(!chunks.is_empty(), "the log holds chunks");
    let (start, len) = chunks[chunks.len() / 2];
    // Past the chunk's header fields (times, sizes, CRC, compression name), well inside
    // its records.
    start + len / 2 + len / 4
}
