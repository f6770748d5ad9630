//! Who may open a socket: the checks made on a WebSocket handshake before it is accepted.
//!
//! - A browser always sends `Origin` on a WebSocket handshake; it must be this server's own
//!   origin (`http://` + the `Host` the request was sent to), and that host must be a
//!   loopback name or the address the server is bound to. A page from any other site, or
//!   one that reached us by DNS rebinding (its `Host` is its own name), is refused.
//! - A handshake with no `Origin` is not from a browser page (a script, a test); it passes
//!   this check and still needs the token where one is set.
//! - With a token (required on a non-loopback bind), every socket presents it as the
//!   `token` query parameter.

use std::net::IpAddr;

/// Why a handshake was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// `Origin` is not this server's.
    ForeignOrigin(String),
    /// The token is missing or wrong.
    Token,
}

impl Refusal {
    /// The text sent back with the 403.
    pub fn message(&self) -> String {
        match self {
            Self::ForeignOrigin(o) => format!(
                "origin {o:?} is not this server's: open the page from the address vguide serve printed"
            ),
            Self::Token => {
                "this server needs its token: open the page with ?token=... as vguide serve printed"
                    .into()
            }
        }
    }
}

/// The access rules of one server.
#[derive(Debug, Clone)]
pub struct Access {
    /// The address bound to.
    pub bind: IpAddr,
    /// The token every socket must present, if set.
    pub token: Option<String>,
}

/// True for `localhost`, `127.x.y.z` and `[::1]` (with or without a port).
fn is_loopback_host(host: &str) -> bool {
    let name = strip_port(host);
    name.eq_ignore_ascii_case("localhost")
        || name
            .trim_start_matches('[')
            .trim_end_matches(']')
            .parse::<IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

fn strip_port(host: &str) -> &str {
    if let Some(rest) = host.strip_prefix('[') {
        return rest.split(']').next().unwrap_or(rest);
    }
    host.rsplit_once(':').map_or(host, |(h, _)| h)
}

/// Compares in time independent of where the strings differ.
fn same_secret(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

/// The value of `name` in a query string.
pub fn query_param<'a>(query: &'a str, name: &str) -> Option<&'a str> {
    query
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == name)
        .map(|(_, v)| v)
}

impl Access {
    /// Checks a handshake's `Origin` and `Host` headers and its query string.
    pub fn check(
        &self,
        origin: Option<&str>,
        host: Option<&str>,
        query: &str,
    ) -> Result<(), Refusal> {
        if let Some(origin) = origin {
            let host = host.unwrap_or("");
            let own = format!("http://{host}");
            let host_ok = is_loopback_host(host)
                || strip_port(host)
                    .trim_start_matches('[')
                    .trim_end_matches(']')
                    .parse::<IpAddr>()
                    .is_ok_and(|ip| ip == self.bind);
            if !(origin.eq_ignore_ascii_case(&own) && host_ok) {
                return Err(Refusal::ForeignOrigin(origin.to_string()));
            }
        }
        if let Some(token) = &self.token {
            match query_param(query, "token") {
                Some(given) if same_secret(given, token) => {}
                _ => return Err(Refusal::Token),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loopback(token: Option<&str>) -> Access {
        Access {
            bind: "127.0.0.1".parse().unwrap(),
            token: token.map(str::to_string),
        }
    }

    #[test]
    fn the_own_origin_passes_and_others_do_not() {
        let a = loopback(None);
        let host = Some("127.0.0.1:8080");
        assert!(a.check(Some("http://127.0.0.1:8080"), host, "").is_ok());
        assert!(
            a.check(Some("http://localhost:8080"), Some("localhost:8080"), "")
                .is_ok()
        );
        assert!(
            a.check(None, host, "").is_ok(),
            "no Origin: not a browser page"
        );
        for foreign in [
            "http://evil.example",
            "http://127.0.0.1:9999",
            "null",
            "https://127.0.0.1:8080",
        ] {
            assert_eq!(
                a.check(Some(foreign), host, ""),
                Err(Refusal::ForeignOrigin(foreign.into())),
                "{foreign}"
            );
        }
        // DNS rebinding: the page's own name in both headers, but not a name of ours.
        assert!(
            a.check(
                Some("http://evil.example:8080"),
                Some("evil.example:8080"),
                ""
            )
            .is_err()
        );
    }

    #[test]
    fn the_token_is_required_where_set() {
        let a = loopback(Some("s3cret"));
        assert_eq!(a.check(None, None, ""), Err(Refusal::Token));
        assert_eq!(a.check(None, None, "token=nope"), Err(Refusal::Token));
        assert_eq!(a.check(None, None, "token=s3cre"), Err(Refusal::Token));
        assert!(a.check(None, None, "x=1&token=s3cret").is_ok());
    }

    #[test]
    fn hosts_with_ports_and_brackets_are_read() {
        assert!(is_loopback_host("[::1]:8080"));
        assert!(is_loopback_host("127.0.0.2"));
        assert!(is_loopback_host("LOCALHOST:1"));
        assert!(!is_loopback_host("10.0.0.1:8080"));
        let a = Access {
            bind: "10.0.0.5".parse().unwrap(),
            token: None,
        };
        assert!(
            a.check(Some("http://10.0.0.5:8080"), Some("10.0.0.5:8080"), "")
                .is_ok()
        );
        assert!(
            a.check(Some("http://10.0.0.6:8080"), Some("10.0.0.6:8080"), "")
                .is_err()
        );
    }
}
