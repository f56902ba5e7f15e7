//! The outer framing of an `.rrd` file, checked before Rerun's decoder sees a byte: a stream
//! header (`RRF2`, version, options), then messages of a 16-byte header (kind, length, both
//! little-endian u64) and a payload, an end-of-stream message and a stream footer.
//!
//! Rerun's decoder trusts a message's announced length and allocates it; a corrupted header that
//! announces exabytes would abort the program. Scanning the headers against the file's real size
//! first bounds every allocation, and tells the two kinds of damage apart: a file **cut short**
//! (a crash, `kill -9`, a full disk, a truncated copy: everything before the cut is good) and a
//! file **corrupted** (bytes that cannot be a recording's, somewhere inside).

use std::io::{Read, Seek, SeekFrom};

pub const STREAM_HEADER_BYTES: u64 = 12;
pub const MESSAGE_HEADER_BYTES: u64 = 16;
/// The stream footer with its single entry, as Rerun 0.36 writes it.
pub const STREAM_FOOTER_BYTES: u64 = 32;
const FOURCC: &[u8; 4] = b"RRF2";
const FOOTER_ENTRY_BYTES: u64 = 20;
const FOOTER_ID: &[u8; 4] = b"FOOT";
/// Message kinds: end of stream, store info, Arrow data, blueprint activation.
const KIND_END: u64 = 0;
const KIND_LAST: u64 = 3;
/// No message Rerun writes comes near this: a longer one announced by a header is corruption,
/// not a cut (a cut leaves a plausible length with too few bytes behind it).
pub const MAX_PLAUSIBLE_MESSAGE_BYTES: u64 = 256 * 1024 * 1024;

/// What is wrong with a file, and where.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Damage {
    /// The file ends early; everything before `offset` is whole.
    CutShort { offset: u64, detail: String },
    /// Bytes at `offset` are not a recording's.
    Corrupt { offset: u64, detail: String },
}

impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Damage::CutShort { offset, detail } => {
                write!(f, "cut short at byte {offset}: {detail}")
            }
            Damage::Corrupt { offset, detail } => write!(f, "corrupted at byte {offset}: {detail}"),
        }
    }
}

/// The result of a scan: how many leading bytes hold whole messages, and what stopped it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Scan {
    /// Bytes from the start that hold only whole messages (and headers and footers).
    pub whole_bytes: u64,
    /// Whole messages in those bytes.
    pub messages: u64,
    /// The writer closed the stream properly (an end-of-stream message and its footer).
    pub finished: bool,
    pub damage: Option<Damage>,
}

/// Why a file is not a recording at all.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum NotARecording {
    Empty,
    /// It does not start with a Rerun stream header.
    WrongMagic([u8; 4]),
}

fn read_exact_at(
    file: &mut (impl Read + Seek),
    offset: u64,
    buf: &mut [u8],
) -> std::io::Result<()> {
    file.seek(SeekFrom::Start(offset))?;
    file.read_exact(buf)
}

/// A scan stopped by corruption at `offset`, with `whole_bytes` of whole messages before it.
fn corrupt(whole_bytes: u64, messages: u64, offset: u64, detail: String) -> Scan {
    Scan {
        whole_bytes,
        messages,
        finished: false,
        damage: Some(Damage::Corrupt { offset, detail }),
    }
}

/// Where each message (but the end-of-stream markers) starts, in the first `whole_bytes` of a
/// file [`scan`] found whole: the n-th message Rerun's decoder gives starts at the n-th offset,
/// so that a message that does not decode is named by its byte.
pub fn message_offsets(
    file: &mut (impl Read + Seek),
    whole_bytes: u64,
) -> std::io::Result<Vec<u64>> {
    let mut offsets = vec![];
    let mut pos = 0u64;
    while pos + MESSAGE_HEADER_BYTES <= whole_bytes {
        let mut header = [0u8; 16];
        read_exact_at(file, pos, &mut header)?;
        if &header[..4] == FOURCC {
            pos += STREAM_HEADER_BYTES;
            continue;
        }
        let kind = u64::from_le_bytes(header[..8].try_into().expect("8 bytes"));
        let size = u64::from_le_bytes(header[8..].try_into().expect("8 bytes"));
        let end = pos
            .saturating_add(MESSAGE_HEADER_BYTES)
            .saturating_add(size);
        if kind != KIND_END {
            offsets.push(pos);
            pos = end;
            continue;
        }
        pos = end;
        if pos + STREAM_FOOTER_BYTES <= whole_bytes {
            let mut footer = [0u8; 8];
            read_exact_at(file, pos + FOOTER_ENTRY_BYTES, &mut footer)?;
            if &footer[..4] == FOURCC && &footer[4..] == FOOTER_ID {
                pos += STREAM_FOOTER_BYTES;
            }
        }
    }
    Ok(offsets)
}

/// Scans the framing of a file of `len` bytes.
pub fn scan(
    file: &mut (impl Read + Seek),
    len: u64,
) -> std::io::Result<Result<Scan, NotARecording>> {
    let cut = |offset: u64, detail: String, messages: u64| Scan {
        whole_bytes: offset,
        messages,
        finished: false,
        damage: Some(Damage::CutShort { offset, detail }),
    };
    if len == 0 {
        return Ok(Err(NotARecording::Empty));
    }
    let mut head = [0u8; 4];
    let n = len.min(4) as usize;
    read_exact_at(file, 0, &mut head[..n])?;
    if head[..n] != FOURCC[..n] {
        return Ok(Err(NotARecording::WrongMagic(head)));
    }
    let mut pos = 0u64;
    let mut messages = 0u64;
    // A file may hold several streams one after another (`cat a.rrd b.rrd`).
    loop {
        if len - pos < STREAM_HEADER_BYTES {
            return Ok(Ok(cut(
                pos,
                format!(
                    "the file ends inside a stream header ({} of 12 bytes)",
                    len - pos
                ),
                messages,
            )));
        }
        let mut magic = [0u8; 4];
        read_exact_at(file, pos, &mut magic)?;
        if &magic != FOURCC {
            return Ok(Ok(corrupt(
                pos,
                messages,
                pos,
                format!("expected a stream header (RRF2), found {magic:02x?}"),
            )));
        }
        pos += STREAM_HEADER_BYTES;
        loop {
            if pos == len {
                return Ok(Ok(cut(
                    pos,
                    "no end-of-stream marker: the writer did not finish (a crash, kill -9, a \
                     full disk, a copy taken while recording, or a recording still being written); every message before it is whole"
                        .into(),
                    messages,
                )));
            }
            if len - pos < MESSAGE_HEADER_BYTES {
                return Ok(Ok(cut(
                    pos,
                    format!(
                        "the file ends inside a message header ({} of 16 bytes)",
                        len - pos
                    ),
                    messages,
                )));
            }
            let mut header = [0u8; 16];
            read_exact_at(file, pos, &mut header)?;
            let kind = u64::from_le_bytes(header[..8].try_into().expect("8 bytes"));
            let size = u64::from_le_bytes(header[8..].try_into().expect("8 bytes"));
            let corrupt_here = |detail: String| corrupt(pos, messages, pos, detail);
            if kind > KIND_LAST {
                return Ok(Ok(corrupt_here(format!(
                    "message header of unknown kind {kind} (kinds are 0 to {KIND_LAST})"
                ))));
            }
            let room = len - pos - MESSAGE_HEADER_BYTES;
            if size > room {
                return Ok(Ok(if size > MAX_PLAUSIBLE_MESSAGE_BYTES {
                    corrupt_here(format!(
                        "a message header announces {size} bytes, more than any message and more \
                         than the {room} bytes left in the file"
                    ))
                } else {
                    cut(
                        pos,
                        format!("the last message needs {size} bytes and the file has {room} left"),
                        messages,
                    )
                }));
            }
            let end = pos + MESSAGE_HEADER_BYTES + size;
            if kind != KIND_END {
                pos = end;
                messages += 1;
                continue;
            }
            // End of stream: a footer follows (an empty end message may have none).
            if len - end < STREAM_FOOTER_BYTES {
                if size == 0 && len == end {
                    return Ok(Ok(Scan {
                        whole_bytes: end,
                        messages,
                        finished: true,
                        damage: None,
                    }));
                }
                return Ok(Ok(cut(
                    pos,
                    "the file ends inside the stream footer".into(),
                    messages,
                )));
            }
            // One 20-byte entry, then `RRF2`, `FOOT` and the entry count.
            let mut footer = [0u8; 8];
            read_exact_at(file, end + FOOTER_ENTRY_BYTES, &mut footer)?;
            if &footer[..4] != FOURCC || &footer[4..] != FOOTER_ID {
                return Ok(Ok(corrupt(
                    pos,
                    messages,
                    end,
                    "the stream footer after the end-of-stream message is damaged".into(),
                )));
            }
            pos = end + STREAM_FOOTER_BYTES;
            if pos == len {
                return Ok(Ok(Scan {
                    whole_bytes: pos,
                    messages,
                    finished: true,
                    damage: None,
                }));
            }
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    fn message(kind: u64, payload: &[u8]) -> Vec<u8> {
        let mut m = kind.to_le_bytes().to_vec();
        m.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        m.extend_from_slice(payload);
        m
    }

    fn stream(messages: &[Vec<u8>], finish: bool) -> Vec<u8> {
        let mut f = b"RRF2\0\x24\x03\0\x01\x02\0\0".to_vec();
        for m in messages {
            f.extend_from_slice(m);
        }
        if finish {
            f.extend_from_slice(&message(KIND_END, b"manifest"));
            f.extend_from_slice(&[0u8; 20]);
            f.extend_from_slice(b"RRF2FOOT\x01\0\0\0");
        }
        f
    }

    fn scan_bytes(b: &[u8]) -> Scan {
        scan(&mut Cursor::new(b), b.len() as u64).unwrap().unwrap()
    }

    #[test]
    fn a_finished_stream_is_whole() {
        let f = stream(&[message(1, b"info"), message(2, b"data")], true);
        let s = scan_bytes(&f);
        assert!(s.finished && s.damage.is_none());
        assert_eq!((s.whole_bytes, s.messages), (f.len() as u64, 2));
    }

    #[test]
    fn every_cut_is_cut_short_and_keeps_the_whole_messages() {
        let f = stream(&[message(1, b"info"), message(2, b"data-data")], true);
        let first_two = 12 + 16 + 4 + 16 + 9;
        for cut in 1..f.len() {
            let s = scan_bytes(&f[..cut]);
            assert!(
                matches!(s.damage, Some(Damage::CutShort { .. })),
                "cut at {cut}: {s:?}"
            );
            assert!(s.whole_bytes <= cut as u64);
            if cut >= first_two {
                assert_eq!(s.messages, 2, "cut at {cut}");
            }
        }
    }

    #[test]
    fn an_absurd_length_is_corruption_not_a_cut() {
        let mut bad = message(2, b"");
        bad[8..16].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
        let f = stream(&[message(1, b"info"), bad], false);
        let s = scan_bytes(&f);
        assert!(
            matches!(s.damage, Some(Damage::Corrupt { offset: 32, .. })),
            "{s:?}"
        );
        assert_eq!(s.messages, 1);
    }

    #[test]
    fn an_unknown_kind_is_corruption() {
        let f = stream(&[message(1, b"info"), message(77, b"x")], true);
        assert!(matches!(
            scan_bytes(&f).damage,
            Some(Damage::Corrupt { .. })
        ));
    }

    #[test]
    fn not_a_recording_is_said_so() {
        let r = scan(&mut Cursor::new(b"PK\x03\x04zip"), 7).unwrap();
        assert!(matches!(r, Err(NotARecording::WrongMagic(_))));
        assert_eq!(
            scan(&mut Cursor::new(b""), 0).unwrap(),
            Err(NotARecording::Empty)
        );
    }

    #[test]
    fn concatenated_streams_are_read_through() {
        let mut f = stream(&[message(1, b"a")], true);
        f.extend(stream(&[message(1, b"b")], true));
        let s = scan_bytes(&f);
        assert!(s.finished && s.damage.is_none());
        assert_eq!(s.messages, 2);
    }
}
