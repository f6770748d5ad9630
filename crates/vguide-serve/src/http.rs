//! The HTTP side of the one port: the request head is read without consuming it (so a
//! WebSocket upgrade can be handed to tungstenite whole), and the page's three assets,
//! embedded in the binary, are served from memory.

use std::io::{ErrorKind, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

/// Largest request head read, bytes.
pub const MAX_HEAD_BYTES: usize = 8 * 1024;
/// Time a client has to send its request head.
pub const HEAD_TIMEOUT: Duration = Duration::from_secs(5);

/// The page.
pub const INDEX_HTML: &str = include_str!("../assets/index.html");
/// Its script.
pub const APP_JS: &str = include_str!("../assets/app.js");
/// Its style.
pub const STYLE_CSS: &str = include_str!("../assets/style.css");

/// What a request asks for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Head {
    /// `GET`, ...
    pub method: String,
    /// The path, without the query.
    pub path: String,
    /// The query string (without `?`).
    pub query: String,
    /// `Origin`, if sent.
    pub origin: Option<String>,
    /// `Host`, if sent.
    pub host: Option<String>,
    /// An `Upgrade: websocket` request.
    pub upgrade: bool,
}

/// Why a head could not be read.
#[derive(Debug)]
pub enum HeadError {
    /// Over [`MAX_HEAD_BYTES`].
    TooLarge,
    /// Not HTTP.
    Malformed(String),
    /// The client went away or was too slow.
    Io(std::io::Error),
}

/// Peeks at the stream until a whole request head is there, and parses it.
pub fn peek_head(stream: &TcpStream) -> Result<Head, HeadError> {
    stream
        .set_read_timeout(Some(Duration::from_millis(100)))
        .map_err(HeadError::Io)?;
    let deadline = Instant::now() + HEAD_TIMEOUT;
    let mut buf = vec![0u8; MAX_HEAD_BYTES];
    loop {
        let n = match stream.peek(&mut buf) {
            Ok(0) => return Err(HeadError::Io(ErrorKind::UnexpectedEof.into())),
            Ok(n) => n,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => 0,
            Err(e) => return Err(HeadError::Io(e)),
        };
        if n > 0 {
            let mut headers = [httparse::EMPTY_HEADER; 32];
            let mut request = httparse::Request::new(&mut headers);
            match request.parse(&buf[..n]) {
                Ok(httparse::Status::Complete(_)) => return Ok(head(&request)),
                Ok(httparse::Status::Partial) if n == buf.len() => {
                    return Err(HeadError::TooLarge);
                }
                Ok(httparse::Status::Partial) => {}
                Err(e) => return Err(HeadError::Malformed(e.to_string())),
            }
        }
        if Instant::now() > deadline {
            return Err(HeadError::Io(ErrorKind::TimedOut.into()));
        }
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn head(request: &httparse::Request) -> Head {
    let header = |name: &str| {
        request
            .headers
            .iter()
            .find(|h| h.name.eq_ignore_ascii_case(name))
            .and_then(|h| std::str::from_utf8(h.value).ok())
            .map(str::to_string)
    };
    let target = request.path.unwrap_or("/");
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    Head {
        method: request.method.unwrap_or("").to_string(),
        path: path.to_string(),
        query: query.to_string(),
        origin: header("origin"),
        host: header("host"),
        upgrade: header("upgrade").is_some_and(|u| u.eq_ignore_ascii_case("websocket")),
    }
}

/// Consumes what was peeked (up to the end of the head) so the response follows it.
fn consume_head(stream: &mut TcpStream) {
    use std::io::Read;
    let mut buf = vec![0u8; MAX_HEAD_BYTES];
    let Ok(n) = stream.peek(&mut buf) else {
        return;
    };
    let end = buf[..n]
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .map_or(n, |i| i + 4);
    let _ = stream.read_exact(&mut buf[..end]);
}

/// Writes a whole response and closes the connection.
pub fn respond(stream: &mut TcpStream, status: &str, content_type: &str, body: &[u8]) {
    consume_head(stream);
    let _ = write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    let _ = stream.write_all(body);
    let _ = stream.flush();
}

/// The asset at `path`, with its content type.
pub fn asset(path: &str) -> Option<(&'static str, &'static str)> {
    Some(match path {
        "/" | "/index.html" => ("text/html; charset=utf-8", INDEX_HTML),
        "/app.js" => ("text/javascript; charset=utf-8", APP_JS),
        "/style.css" => ("text/css; charset=utf-8", STYLE_CSS),
        _ => return None,
    })
}
