//! A structural check of an MCAP file before the `mcap` crate reads it. That reader sizes
//! buffers from the lengths it finds (a string's, a chunk's, a record's inside a chunk)
//! before checking them against the bytes that are there: one flipped bit asked it for
//! 72 PB, another for 1.3 GB. So every length-prefixed field of every record, at the top
//! level and inside each chunk, is checked here against the bytes its record holds, and
//! chunks against the size vguide writes. Only then is the file handed to the reader.

/// Largest chunk a log may declare, uncompressed (vguide writes 1 MiB chunks).
pub const MAX_CHUNK_BYTES: u64 = 64 << 20;

/// The fields of a record, in order, as the MCAP specification lays them out.
#[derive(Clone, Copy)]
enum Field {
    /// A fixed number of bytes.
    Fixed(usize),
    /// A u32 byte length and that many bytes (a string or byte array).
    Str,
    /// A u32 byte length and that many bytes of string-to-string pairs.
    StrMap,
    /// A u32 byte length and that many bytes of fixed-size entries of this size.
    Array(usize),
    /// A u64 byte length and that many bytes.
    Bytes64,
    /// Whatever remains.
    Rest,
}

use Field::*;

fn layout(op: u8) -> &'static [Field] {
    match op {
        0x01 => &[Str, Str],                             // header: profile, library
        0x02 => &[Fixed(8), Fixed(8), Fixed(4)],         // footer
        0x03 => &[Fixed(2), Str, Str, Str],              // schema: id, name, encoding, data
        0x04 => &[Fixed(2), Fixed(2), Str, Str, StrMap], // channel
        0x05 => &[Fixed(2), Fixed(4), Fixed(8), Fixed(8), Rest], // message
        0x06 => &[Fixed(8), Fixed(8), Fixed(8), Fixed(4), Str, Bytes64], // chunk
        0x07 => &[Fixed(2), Array(16)],                  // message index
        0x08 => &[Fixed(32), Array(10), Fixed(8), Str, Fixed(16)], // chunk index
        0x09 => &[Fixed(16), Str, Str, Bytes64, Fixed(4)], // attachment
        0x0A => &[Fixed(40), Str, Str],                  // attachment index
        0x0B => &[Fixed(8), Fixed(2), Fixed(16), Fixed(16), Array(10)], // statistics
        0x0C => &[Str, StrMap],                          // metadata
        0x0D => &[Fixed(16), Str],                       // metadata index
        0x0E => &[Fixed(17)],                            // summary offset
        0x0F => &[Fixed(4)],                             // data end
        _ => &[Rest],                                    // unknown records are skipped
    }
}

fn u32_at(b: &[u8], at: usize) -> Option<usize> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?) as usize)
}

fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// The byte range of each field of a record body, or `None` if a length runs past it.
fn fields(op: u8, body: &[u8]) -> Option<Vec<(Field, usize, usize)>> {
    let mut at = 0usize;
    let mut out = Vec::new();
    for &field in layout(op) {
        let (start, end) = match field {
            Fixed(n) => (at, at.checked_add(n)?),
            Str | StrMap | Array(_) => (at + 4, (at + 4).checked_add(u32_at(body, at)?)?),
            Bytes64 => {
                let n = usize::try_from(u64_at(body, at)?).ok()?;
                (at + 8, (at + 8).checked_add(n)?)
            }
            Rest => (at, body.len()),
        };
        if end > body.len() {
            return None;
        }
        if let StrMap = field {
            string_pairs(&body[start..end])?;
        }
        if let Array(size) = field {
            if (end - start) % size != 0 {
                return None;
            }
        }
        out.push((field, start, end));
        at = end;
    }
    Some(out)
}

/// A map of string keys to string values fits its byte range.
fn string_pairs(map: &[u8]) -> Option<()> {
    let mut at = 0usize;
    while at < map.len() {
        at = (at + 4).checked_add(u32_at(map, at)?)?;
        if at > map.len() {
            return None;
        }
    }
    Some(())
}

/// Walks records `(op u8, len u64, body)` in `bytes`; `each` sees every record's op and
/// body. At the top level a record cut short is a killed run's last bytes and ends the
/// walk quietly; inside a chunk (`strict`) it is damage.
fn walk(
    bytes: &[u8],
    strict: bool,
    mut each: impl FnMut(u8, &[u8]) -> Result<(), String>,
) -> Result<(), String> {
    let cut = |at: usize| {
        if strict {
            Err(format!("a record inside a chunk is cut short at byte {at}"))
        } else {
            Ok(())
        }
    };
    let mut at = 0usize;
    while at < bytes.len() {
        let (Some(&op), Some(len)) = (bytes.get(at), u64_at(bytes, at + 1)) else {
            return cut(at);
        };
        // A length past the end is a record cut short: the writer streams a chunk with a
        // placeholder length (u64::MAX) and fills it in when the chunk closes.
        let Some(end) = usize::try_from(len)
            .ok()
            .and_then(|n| (at + 9).checked_add(n))
        else {
            return cut(at);
        };
        if end > bytes.len() {
            return cut(at);
        }
        each(op, &bytes[at + 9..end])?;
        at = end;
    }
    Ok(())
}

fn check_record(op: u8, body: &[u8], inside_chunk: bool) -> Result<(), String> {
    let Some(parts) = fields(op, body) else {
        return Err(format!(
            "a record of type {op:#04x} has a length that runs past its end"
        ));
    };
    if op != 0x06 {
        return Ok(());
    }
    if inside_chunk {
        return Err("a chunk inside a chunk".into());
    }
    let uncompressed = u64_at(body, 16).unwrap_or(u64::MAX);
    if uncompressed > MAX_CHUNK_BYTES {
        return Err(format!(
            "a chunk declares {uncompressed} bytes uncompressed (at most {MAX_CHUNK_BYTES})"
        ));
    }
    let (_, cs, ce) = parts[4];
    let (_, ds, de) = parts[5];
    let content = match &body[cs..ce] {
        b"" => body[ds..de].to_vec(),
        b"lz4" => {
            use std::io::Read;
            let mut out = Vec::new();
            let decoder = lz4::Decoder::new(&body[ds..de]).map_err(|e| e.to_string())?;
            decoder
                .take(uncompressed)
                .read_to_end(&mut out)
                .map_err(|e| format!("a chunk does not decompress: {e}"))?;
            out
        }
        other => {
            return Err(format!(
                "a chunk uses compression {:?}",
                String::from_utf8_lossy(other)
            ));
        }
    };
    walk(&content, true, |op, body| check_record(op, body, true))
}

/// Why the file cannot be handed to the reader, if it cannot.
pub fn untrusted(bytes: &[u8]) -> Option<String> {
    let records = bytes.get(8..)?;
    walk(records, false, |op, body| check_record(op, body, false)).err()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_string_longer_than_its_record_is_caught() {
        // A metadata record whose name claims 1.3 GB.
        let mut body = Vec::new();
        body.extend_from_slice(&1_354_250_288u32.to_le_bytes());
        body.extend_from_slice(b"vguide");
        let mut file = b"\x89MCAP0\r\n".to_vec();
        file.push(0x0C);
        file.extend_from_slice(&(body.len() as u64).to_le_bytes());
        file.extend_from_slice(&body);
        assert!(untrusted(&file).is_some_and(|why| why.contains("0x0c")));
        // The same record with an honest length passes.
        let mut ok = Vec::new();
        ok.extend_from_slice(&6u32.to_le_bytes());
        ok.extend_from_slice(b"vguide");
        ok.extend_from_slice(&0u32.to_le_bytes());
        let mut file = b"\x89MCAP0\r\n".to_vec();
        file.push(0x0C);
        file.extend_from_slice(&(ok.len() as u64).to_le_bytes());
        file.extend_from_slice(&ok);
        assert_eq!(untrusted(&file), None);
    }
}
