//! The server: one port for the page and its sockets, a thread per socket, and a
//! broadcaster that sends the state to every socket at 60 Hz.

use std::collections::HashMap;
use std::io::ErrorKind;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tungstenite::Message;
use tungstenite::protocol::WebSocketConfig;

use crate::access::Access;
use crate::error::ServeError;
use crate::http::{self, HeadError};
use crate::options::ServeConfig;
use crate::protocol;
use crate::socket::{self, Outbox};
use crate::trainer::Trainer;

/// Largest frame or message a socket may send, bytes (a guide of about 40 000 points).
pub const MAX_FRAME_BYTES: usize = 4 << 20;
/// Most sockets at once.
pub const MAX_SOCKETS: usize = 32;
/// State frames per second.
pub const STATE_HZ: f64 = 60.0;
/// Counters, for tests and the load check.
#[derive(Debug, Default)]
pub struct Stats {
    /// Command frames received.
    pub commands: AtomicU64,
    /// Replies (success or error) sent.
    pub replies: AtomicU64,
    /// State frames a socket skipped because a newer one came before it was sent.
    pub skipped_states: AtomicU64,
    /// State frames left for sockets.
    pub states: AtomicU64,
}

struct Shared {
    realtime: bool,
    trainer: Mutex<Trainer>,
    outboxes: Mutex<HashMap<u64, Arc<Outbox>>>,
    next_id: AtomicU64,
    access: Access,
    stop: AtomicBool,
    stats: Stats,
    ended: Mutex<Option<String>>,
}

impl Shared {
    /// With a real-time servo thread, the server's threads stay off its CPU.
    fn keep_off_servo_cpu(&self) {
        if self.realtime {
            let _ = vguide_device::rt::keep_off_cpu(vguide_device::rt::servo_cpu());
        }
    }

    fn trainer(&self) -> MutexGuard<'_, Trainer> {
        self.trainer.lock().unwrap_or_else(|p| p.into_inner())
    }
    fn outboxes(&self) -> MutexGuard<'_, HashMap<u64, Arc<Outbox>>> {
        self.outboxes.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// A running server.
pub struct Server {
    addr: SocketAddr,
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    token: Option<String>,
}

/// Binds, starts the session and the server's threads, and returns at once.
pub fn start(config: ServeConfig) -> Result<Server, ServeError> {
    let listener =
        TcpListener::bind((config.bind, config.port)).map_err(|source| ServeError::Io {
            what: format!("binding {}:{}", config.bind, config.port),
            source,
        })?;
    let addr = listener.local_addr().map_err(|source| ServeError::Io {
        what: "reading the bound address".into(),
        source,
    })?;
    listener
        .set_nonblocking(true)
        .map_err(|source| ServeError::Io {
            what: "configuring the listener".into(),
            source,
        })?;
    let access = Access {
        bind: config.bind,
        token: config.token.clone(),
    };
    let token = config.token.clone();
    let realtime = config.session.realtime;
    let trainer = Trainer::new(config).map_err(ServeError::Option)?;
    let shared = Arc::new(Shared {
        realtime,
        trainer: Mutex::new(trainer),
        outboxes: Mutex::new(HashMap::new()),
        next_id: AtomicU64::new(1),
        access,
        stop: AtomicBool::new(false),
        stats: Stats::default(),
        ended: Mutex::new(None),
    });
    let spawn = |name: &str, f: Box<dyn FnOnce() + Send>| {
        std::thread::Builder::new()
            .name(name.into())
            .spawn(f)
            .map_err(|source| ServeError::Io {
                what: format!("starting the {name} thread"),
                source,
            })
    };
    let (a, b) = (shared.clone(), shared.clone());
    let threads = vec![
        spawn(
            "vguide-accept",
            Box::new(move || accept_loop(&listener, &a)),
        )?,
        spawn("vguide-broadcast", Box::new(move || broadcast_loop(&b)))?,
    ];
    Ok(Server {
        addr,
        shared,
        threads,
        token,
    })
}

impl Server {
    /// The address bound.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address (with the token, where one is set).
    pub fn url(&self) -> String {
        let host = if self.addr.ip().is_unspecified() {
            "127.0.0.1".to_string()
        } else {
            self.addr.ip().to_string()
        };
        let mut url = format!("http://{host}:{}/", self.addr.port());
        if let Some(t) = &self.token {
            url.push_str(&format!("?token={t}"));
        }
        url
    }

    /// The counters.
    pub fn stats(&self) -> &Stats {
        &self.shared.stats
    }

    /// Runs `f` on the trainer (tests, the CLI's status line).
    pub fn with_trainer<T>(&self, f: impl FnOnce(&mut Trainer) -> T) -> T {
        f(&mut self.shared.trainer())
    }

    /// True once the server is stopping (asked to, or its session ended on a signal).
    pub fn is_stopping(&self) -> bool {
        self.shared.stop.load(Ordering::SeqCst)
    }

    /// Asks the server to stop.
    pub fn stop(&self) {
        self.shared.stop.store(true, Ordering::SeqCst);
    }

    /// Stops the threads, ends the session (zero force, device disabled) and returns the
    /// session's report (or why there is none).
    pub fn shutdown(self) -> Result<vguide_session::SessionReport, String> {
        self.stop();
        for t in self.threads {
            let _ = t.join();
        }
        self.shared.trainer().shutdown()
    }
}

/// Serves until the session ends (Ctrl-C, SIGTERM, SIGHUP). `on_ready` gets the server
/// once it listens. Returns the session's report lines.
pub fn run(config: ServeConfig, on_ready: impl FnOnce(&Server)) -> Result<Vec<String>, ServeError> {
    let server = start(config)?;
    on_ready(&server);
    while !server.is_stopping() {
        std::thread::sleep(Duration::from_millis(50));
    }
    let ended = server.shared.ended.lock().ok().and_then(|e| e.clone());
    let mut lines: Vec<String> = ended.into_iter().collect();
    match server.shutdown() {
        Ok(report) => lines.extend(report.lines()),
        Err(e) => lines.push(e),
    }
    Ok(lines)
}

fn accept_loop(listener: &TcpListener, shared: &Arc<Shared>) {
    shared.keep_off_servo_cpu();
    while !shared.stop.load(Ordering::SeqCst) {
        match listener.accept() {
            Ok((stream, _)) => {
                let shared = shared.clone();
                let _ = std::thread::Builder::new()
                    .name("vguide-socket".into())
                    .spawn(move || serve_connection(stream, &shared));
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => {
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(_) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
}

fn serve_connection(mut stream: TcpStream, shared: &Arc<Shared>) {
    shared.keep_off_servo_cpu();
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_nodelay(true);
    let head = match http::peek_head(&stream) {
        Ok(h) => h,
        Err(HeadError::TooLarge) => {
            return http::respond(
                &mut stream,
                "431 Request Header Fields Too Large",
                "text/plain",
                b"request head too large\n",
            );
        }
        Err(HeadError::Malformed(m)) => {
            return http::respond(
                &mut stream,
                "400 Bad Request",
                "text/plain",
                format!("{m}\n").as_bytes(),
            );
        }
        Err(HeadError::Io(_)) => return,
    };
    if head.method != "GET" {
        return http::respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"only GET\n",
        );
    }
    if head.path == "/ws" && head.upgrade {
        if let Err(refusal) =
            shared
                .access
                .check(head.origin.as_deref(), head.host.as_deref(), &head.query)
        {
            return http::respond(
                &mut stream,
                "403 Forbidden",
                "text/plain",
                format!("{}\n", refusal.message()).as_bytes(),
            );
        }
        if shared.outboxes().len() >= MAX_SOCKETS {
            return http::respond(
                &mut stream,
                "503 Service Unavailable",
                "text/plain",
                format!("at most {MAX_SOCKETS} sockets\n").as_bytes(),
            );
        }
        return serve_socket(stream, shared);
    }
    match http::asset(&head.path) {
        Some((kind, body)) => http::respond(&mut stream, "200 OK", kind, body.as_bytes()),
        None => http::respond(&mut stream, "404 Not Found", "text/plain", b"not found\n"),
    }
}

fn socket_config() -> WebSocketConfig {
    let mut c = WebSocketConfig::default();
    c.max_message_size = Some(MAX_FRAME_BYTES);
    c.max_frame_size = Some(MAX_FRAME_BYTES);
    c
}

fn serve_socket(stream: TcpStream, shared: &Arc<Shared>) {
    let _ = stream.set_read_timeout(None);
    let Ok(mut ws) = tungstenite::accept_with_config(stream, Some(socket_config())) else {
        return;
    };
    let Ok((outbox, rx, woken)) = Outbox::new() else {
        return;
    };
    let id = shared.next_id.fetch_add(1, Ordering::SeqCst);
    let hello = {
        let t = shared.trainer();
        json!({"type": "welcome", "you": id, "scene": t.scene(), "controller": t.controller()})
    };
    shared.outboxes().insert(id, outbox.clone());
    if ws.send(Message::text(hello.to_string())).is_ok() {
        let handler = Connection { shared, id };
        socket::run(&mut ws, (&outbox, &rx, &woken), &handler, MAX_FRAME_BYTES);
    }
    shared.outboxes().remove(&id);
    shared.trainer().disconnected(id);
}

/// One socket's view of the server.
struct Connection<'a> {
    shared: &'a Shared,
    id: u64,
}

impl socket::Handler for Connection<'_> {
    fn command(&self, text: &str) -> String {
        let reply = handle_text(self.shared, self.id, text);
        self.shared.stats.replies.fetch_add(1, Ordering::Relaxed);
        reply
    }

    fn stopping(&self) -> bool {
        self.shared.stop.load(Ordering::SeqCst)
    }
}

/// One command frame: parsed, carried out, answered.
fn handle_text(shared: &Shared, id: u64, text: &str) -> String {
    shared.stats.commands.fetch_add(1, Ordering::Relaxed);
    match protocol::parse(text) {
        Err(e) => json!({"type": "error", "id": e.id.map(|i| i.to_json()), "message": e.message}),
        Ok((rid, command)) => {
            let rid = rid.map(|i| i.to_json());
            match shared.trainer().handle(id, command) {
                Ok(mut payload) => {
                    if !payload.is_object() {
                        payload = json!({});
                    }
                    payload["type"] = json!("reply");
                    payload["id"] = rid.unwrap_or(Value::Null);
                    payload["ok"] = json!(true);
                    payload
                }
                Err(message) => json!({"type": "error", "id": rid, "message": message}),
            }
        }
    }
    .to_string()
}

fn broadcast_loop(shared: &Shared) {
    shared.keep_off_servo_cpu();
    let period = Duration::from_secs_f64(1.0 / STATE_HZ);
    let mut next = Instant::now();
    while !shared.stop.load(Ordering::SeqCst) {
        next += period;
        let polled = shared.trainer().poll();
        match polled {
            Ok((frame, messages)) => {
                let mut frames: Vec<(Arc<str>, bool)> = messages
                    .iter()
                    .map(|m| (Arc::from(m.to_string()), true))
                    .collect();
                if let Some(f) = frame {
                    frames.push((Arc::from(f), false));
                }
                send_all(shared, &frames);
            }
            Err(reason) => {
                if let Ok(mut e) = shared.ended.lock() {
                    *e = Some(reason);
                }
                shared.stop.store(true, Ordering::SeqCst);
            }
        }
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else {
            next = now;
        }
    }
}

fn send_all(shared: &Shared, frames: &[(Arc<str>, bool)]) {
    let outboxes = shared.outboxes();
    for outbox in outboxes.values() {
        for (frame, important) in frames {
            if *important {
                outbox.message(frame.clone());
            } else {
                shared.stats.states.fetch_add(1, Ordering::Relaxed);
                if outbox.state(frame.clone()) {
                    shared.stats.skipped_states.fetch_add(1, Ordering::Relaxed);
                }
            }
        }
    }
}
