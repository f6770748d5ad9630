//! A server on a free port with the simulated device and the mouse hand, and a socket
//! client that speaks the protocol.
#![allow(dead_code)]

use std::net::TcpStream;
use std::path::Path;
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use tungstenite::stream::MaybeTlsStream;
use tungstenite::{Message, WebSocket};
use vguide_serve::{ServeOptions, Server};

pub fn options(out: &Path) -> ServeOptions {
    ServeOptions {
        port: 0,
        out_dir: out.to_path_buf(),
        realtime: false,
        signals: false,
        ..ServeOptions::default()
    }
}

pub fn server(out: &Path) -> Server {
    vguide_serve::start(options(out).validate().unwrap()).unwrap()
}

pub struct Client {
    pub ws: WebSocket<MaybeTlsStream<TcpStream>>,
    pub you: u64,
    pub welcome: Value,
    next_id: u64,
}

pub fn stream(ws: &mut WebSocket<MaybeTlsStream<TcpStream>>) -> &mut TcpStream {
    match ws.get_mut() {
        MaybeTlsStream::Plain(s) => s,
        _ => unreachable!("no TLS here"),
    }
}

impl Client {
    pub fn connect(server: &Server) -> Self {
        Self::connect_url(&format!("ws://{}/ws", server.addr()))
    }

    pub fn connect_url(url: &str) -> Self {
        let (mut ws, _) = tungstenite::connect(url).expect("the handshake");
        stream(&mut ws)
            .set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
        let mut c = Self {
            ws,
            you: 0,
            welcome: Value::Null,
            next_id: 1,
        };
        let welcome = c
            .next_of("welcome", Duration::from_secs(5))
            .expect("a welcome");
        c.you = welcome["you"].as_u64().unwrap();
        c.welcome = welcome;
        c
    }

    /// The next message (of any type), or None on timeout.
    pub fn next(&mut self, within: Duration) -> Option<Value> {
        let deadline = Instant::now() + within;
        while Instant::now() < deadline {
            match self.ws.read() {
                Ok(Message::Text(t)) => return Some(serde_json::from_str(t.as_str()).unwrap()),
                Ok(Message::Close(frame)) => {
                    return Some(
                        json!({"type": "closed", "code": frame.map(|f| u16::from(f.code))}),
                    );
                }
                Ok(_) => {}
                Err(tungstenite::Error::Io(e))
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(e) => return Some(json!({"type": "closed", "error": e.to_string()})),
            }
        }
        None
    }

    /// The next message of `kind`, skipping others.
    pub fn next_of(&mut self, kind: &str, within: Duration) -> Option<Value> {
        let deadline = Instant::now() + within;
        while Instant::now() < deadline {
            if let Some(m) = self.next(deadline - Instant::now()) {
                if m["type"] == kind || m["type"] == "closed" {
                    return Some(m);
                }
            }
        }
        None
    }

    /// Sends a command with a fresh id; returns its id.
    pub fn send(&mut self, mut command: Value) -> u64 {
        let id = self.next_id;
        self.next_id += 1;
        command["id"] = json!(id);
        self.ws.send(Message::text(command.to_string())).unwrap();
        id
    }

    /// Sends a command and waits for its reply or error.
    pub fn call(&mut self, command: Value) -> Value {
        let id = self.send(command);
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Some(m) = self.next(Duration::from_millis(500)) {
                if (m["type"] == "reply" || m["type"] == "error") && m["id"] == json!(id) {
                    return m;
                }
                assert_ne!(m["type"], "closed", "the socket closed: {m}");
            }
        }
        panic!("no reply to {id}");
    }

    /// A state frame from now: what was buffered while the test slept is read off first.
    pub fn fresh_state(&mut self) -> Value {
        let until = Instant::now() + Duration::from_millis(300);
        while Instant::now() < until {
            let _ = self.next(Duration::from_millis(20));
        }
        self.state()
    }

    pub fn state(&mut self) -> Value {
        self.next_of("state", Duration::from_secs(5))
            .expect("a state frame")
    }
}

/// The session log the server is writing now.
pub fn session_log(server: &Server) -> std::path::PathBuf {
    server.with_trainer(|t| t.session().unwrap().config().log.clone())
}
