//! The SSH side (russh): the accept loop, the optional PROXY header and the handshake; each
//! connection is one [`Conn`] handler (`conn.rs`), whose writer task sends a session's frames
//! at the client's pace (a slow client fills the session's bounded outbox, which then drops
//! stale frames).
//!
//! What a client may do: authenticate with a public key of the roster (nothing else is
//! offered); open session channels; ask for a PTY, env, a window change, a shell (the lab) or
//! the exec `progress` (their progress as JSON; instructors also `status`). Everything else
//! (other execs, subsystems, port, agent and X11 forwarding) is refused.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::{Duration, Instant};

use russh::keys::PrivateKey;
use russh::server::Config;
use russh::{MethodKind, MethodSet};
use tokio::io::AsyncReadExt;
use tokio::net::{TcpListener, TcpStream};

use super::conn::Conn;
use super::error::ProxyError;
use super::{Class, ClassroomError, Options};

/// How many inputs (reads of the client's bytes, resizes) may wait for a session; past that
/// the connection stops reading (TCP backpressure), no key is dropped.
pub(super) const INPUT_QUEUE: usize = 64;

/// Runs the server until SIGTERM or SIGINT, then tells every session, waits for them to save
/// and close (at most 10 s), and returns.
pub async fn run(class: Arc<Class>, key: PrivateKey, opts: &Options) -> Result<(), ClassroomError> {
    let config = Arc::new(Config {
        methods: MethodSet::from(&[MethodKind::PublicKey][..]),
        keys: vec![key],
        auth_rejection_time: Duration::from_millis(200),
        auth_rejection_time_initial: Some(Duration::ZERO),
        // a dead client's connection goes within two minutes even without a FIN
        keepalive_interval: Some(Duration::from_secs(30)),
        keepalive_max: 3,
        inactivity_timeout: Some(class.limits.idle_timeout + Duration::from_secs(60)),
        nodelay: true,
        ..Default::default()
    });
    let listener =
        TcpListener::bind(opts.listen)
            .await
            .map_err(|source| ClassroomError::Listen {
                addr: opts.listen,
                source,
            })?;
    let local = listener
        .local_addr()
        .map_or_else(|_| opts.listen.to_string(), |a| a.to_string());
    class.log.line(
        "listening",
        &[
            ("addr", &local),
            ("students", &class.roster.students().count().to_string()),
            ("pack", &class.pack.id),
            ("workers", &class.pool.threads().to_string()),
        ],
    );
    let (mut term, mut int) = {
        use tokio::signal::unix::{signal, SignalKind};
        let t = signal(SignalKind::terminate()).map_err(ClassroomError::Signal)?;
        let i = signal(SignalKind::interrupt()).map_err(ClassroomError::Signal)?;
        (t, i)
    };
    let why = loop {
        tokio::select! {
            _ = term.recv() => break "SIGTERM",
            _ = int.recv() => break "SIGINT",
            accepted = listener.accept() => match accepted {
                Ok((stream, peer)) => {
                    let class = Arc::clone(&class);
                    let config = Arc::clone(&config);
                    let proxy = opts.proxy_protocol;
                    tokio::spawn(connection(class, config, stream, peer.to_string(), proxy));
                }
                Err(e) => {
                    class.log.line("accept-error", &[("reason", &e.to_string())]);
                    // e.g. out of file descriptors: do not spin
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
            },
        }
    };
    drop(listener);
    let open = class.sessions().len();
    class.log.line(
        "stopping",
        &[("reason", why), ("sessions", &open.to_string())],
    );
    class.stopping.store(true, Ordering::SeqCst);
    let t0 = Instant::now();
    while !class.sessions().is_empty() && t0.elapsed() < Duration::from_secs(10) {
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    class.log.line(
        "stopped",
        &[("unfinished", &class.sessions().len().to_string())],
    );
    Ok(())
}

/// Reads a PROXY protocol v1 header (`PROXY TCP4 SRC DST SPORT DPORT\r\n`, at most 107
/// bytes, read byte by byte so nothing of the SSH stream is consumed) and returns `SRC:SPORT`.
async fn proxy_header(stream: &mut TcpStream) -> Result<String, ProxyError> {
    let mut line = Vec::with_capacity(108);
    let read = async {
        loop {
            let b = stream.read_u8().await.map_err(ProxyError::Read)?;
            line.push(b);
            if line.ends_with(b"\r\n") {
                return Ok(());
            }
            if line.len() >= 107 {
                return Err(ProxyError::TooLong);
            }
        }
    };
    tokio::time::timeout(Duration::from_secs(5), read)
        .await
        .map_err(|_| ProxyError::Timeout)??;
    let text = String::from_utf8_lossy(&line);
    let parts: Vec<&str> = text.trim_end().split(' ').collect();
    match parts.as_slice() {
        ["PROXY", "TCP4" | "TCP6", src, _dst, sport, _dport] => Ok(if src.contains(':') {
            format!("[{src}]:{sport}")
        } else {
            format!("{src}:{sport}")
        }),
        ["PROXY", "UNKNOWN", ..] => Ok("unknown".into()),
        _ => Err(ProxyError::NotProxy),
    }
}

async fn connection(
    class: Arc<Class>,
    config: Arc<Config>,
    mut stream: TcpStream,
    peer: String,
    proxy: bool,
) {
    let addr = if proxy {
        match proxy_header(&mut stream).await {
            Ok(a) => a,
            Err(e) => {
                class
                    .log
                    .line("refuse", &[("addr", &peer), ("reason", &e.to_string())]);
                return;
            }
        }
    } else {
        peer
    };
    let handler = Conn::new(Arc::clone(&class), addr.clone());
    match russh::server::run_stream(config, stream, handler).await {
        Ok(running) => {
            // Err: the connection broke (a dropped client); the handler's Drop logs it
            let _ = running.await;
        }
        Err(e) => class.log.line(
            "refuse",
            &[
                ("addr", &addr),
                ("reason", &format!("handshake failed: {e}")),
            ],
        ),
    }
}
