//! One WebSocket's thread. The socket is non-blocking; the thread sleeps in `poll(2)` on
//! the socket and on a wake pipe the broadcaster writes to when it leaves a state, so it
//! wakes exactly when there is a command to read or a frame to send (no polling slices),
//! and every state is sent as it comes.

use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;
use std::os::fd::AsRawFd;
use std::os::unix::net::UnixStream;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use tungstenite::protocol::frame::CloseFrame;
use tungstenite::protocol::frame::coding::CloseCode;
use tungstenite::{Message, WebSocket};

/// Messages (scenes, results, errors) queued for a socket; a socket that falls this far
/// behind is closed. State frames are not queued: each socket sends the newest one it has
/// not sent, so a slow tab skips states and never shows old ones.
pub const OUTBOX: usize = 256;
/// A socket that cannot take its pending frames for this long is closed.
pub const WRITE_STALL: Duration = Duration::from_secs(2);

/// What the broadcaster leaves for one socket.
pub struct Outbox {
    messages: SyncSender<Arc<str>>,
    latest_state: Mutex<Option<Arc<str>>>,
    stuck: AtomicBool,
    wake: UnixStream,
}

impl Outbox {
    /// An outbox, the receiving end of its messages and the wake pipe's reading end.
    pub fn new() -> std::io::Result<(Arc<Self>, Receiver<Arc<str>>, UnixStream)> {
        let (tx, rx) = std::sync::mpsc::sync_channel(OUTBOX);
        let (wake, woken) = UnixStream::pair()?;
        wake.set_nonblocking(true)?;
        woken.set_nonblocking(true)?;
        let outbox = Arc::new(Self {
            messages: tx,
            latest_state: Mutex::new(None),
            stuck: AtomicBool::new(false),
            wake,
        });
        Ok((outbox, rx, woken))
    }

    /// Queues a message that must arrive (a full queue marks the socket stuck).
    pub fn message(&self, frame: Arc<str>) {
        if self.messages.try_send(frame).is_err() {
            self.stuck.store(true, Ordering::SeqCst);
        }
        self.wake();
    }

    /// Leaves the newest state; true if an unsent older one was replaced.
    pub fn state(&self, frame: Arc<str>) -> bool {
        let replaced = self
            .latest_state
            .lock()
            .map(|mut slot| slot.replace(frame).is_some())
            .unwrap_or(false);
        self.wake();
        replaced
    }

    fn wake(&self) {
        // A full pipe already holds a wake-up.
        let _ = (&self.wake).write(&[1]);
    }

    fn take_state(&self) -> Option<Arc<str>> {
        self.latest_state.lock().ok().and_then(|mut s| s.take())
    }
}

/// What the socket's owner does with a text frame: the reply to send.
pub trait Handler {
    /// The reply to one command frame.
    fn command(&self, text: &str) -> String;
    /// True once the server is stopping.
    fn stopping(&self) -> bool;
}

fn would_block(e: &tungstenite::Error) -> bool {
    matches!(e, tungstenite::Error::Io(io) if io.kind() == ErrorKind::WouldBlock)
}

fn close(ws: &mut WebSocket<TcpStream>, code: CloseCode, reason: String) {
    let _ = ws.close(Some(CloseFrame {
        code,
        reason: reason.into(),
    }));
    let _ = ws.flush();
}

/// Reads what has arrived and answers it. `false` once the socket is done.
fn read_all(ws: &mut WebSocket<TcpStream>, handler: &impl Handler, max_frame: usize) -> bool {
    loop {
        let reply = match ws.read() {
            Ok(Message::Text(text)) => handler.command(text.as_str()),
            Ok(Message::Binary(_)) => serde_json::json!({"type": "error", "id": null,
                "message": "binary frames are not commands: send JSON text (docs/serve.md)"})
            .to_string(),
            Ok(Message::Close(_)) => {
                let _ = ws.flush();
                return false;
            }
            Ok(_) => continue,
            Err(e) if would_block(&e) => return true,
            Err(tungstenite::Error::Capacity(e)) => {
                close(
                    ws,
                    CloseCode::Size,
                    format!("{e}; frames are limited to {max_frame} bytes"),
                );
                return false;
            }
            Err(_) => return false,
        };
        match ws.write(Message::text(reply)) {
            Ok(()) => {}
            Err(e) if would_block(&e) => {}
            Err(_) => return false,
        }
    }
}

/// Sleeps until the socket is readable (or writable, when frames are pending) or the wake
/// pipe has a byte, at most 250 ms.
fn sleep(stream: &TcpStream, woken: &UnixStream, pending: bool) {
    let mut fds = [
        libc::pollfd {
            fd: stream.as_raw_fd(),
            events: libc::POLLIN | if pending { libc::POLLOUT } else { 0 },
            revents: 0,
        },
        libc::pollfd {
            fd: woken.as_raw_fd(),
            events: libc::POLLIN,
            revents: 0,
        },
    ];
    // SAFETY: `fds` is a valid array of two pollfd for the duration of the call, and both
    // descriptors stay open (borrowed) while it runs.
    unsafe {
        libc::poll(fds.as_mut_ptr(), 2, 250);
    }
}

/// Serves one socket until it closes, fails, stalls or the server stops.
pub fn run(
    ws: &mut WebSocket<TcpStream>,
    (outbox, rx, woken): (&Outbox, &Receiver<Arc<str>>, &UnixStream),
    handler: &impl Handler,
    max_frame: usize,
) {
    if ws.get_mut().set_nonblocking(true).is_err() {
        return;
    }
    let mut stalled_since: Option<Instant> = None;
    loop {
        if !read_all(ws, handler, max_frame) {
            return;
        }
        if handler.stopping() {
            close(ws, CloseCode::Away, "the session ended".into());
            return;
        }
        if outbox.stuck.load(Ordering::SeqCst) {
            close(
                ws,
                CloseCode::Policy,
                format!("{OUTBOX} messages behind: reconnect"),
            );
            return;
        }
        let mut drain = [0u8; 64];
        while matches!((&*woken).read(&mut drain), Ok(n) if n > 0) {}
        for frame in std::iter::from_fn(|| rx.try_recv().ok()).chain(outbox.take_state()) {
            match ws.write(Message::text(frame.to_string())) {
                Ok(()) => {}
                Err(e) if would_block(&e) => {}
                Err(_) => return,
            }
        }
        let pending = match ws.flush() {
            Ok(()) => false,
            Err(e) if would_block(&e) => true,
            Err(_) => return,
        };
        if pending {
            let since = *stalled_since.get_or_insert_with(Instant::now);
            if since.elapsed() > WRITE_STALL {
                return;
            }
        } else {
            stalled_since = None;
        }
        sleep(ws.get_ref(), woken, pending);
    }
}
