//! One SSH connection: its russh [`Handler`] (authentication against the roster, session
//! channels, PTY, env, window changes, the lab or an exec), and the task that sends a
//! session's frames at the client's pace.

use std::collections::HashMap;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{sync_channel, SyncSender, TrySendError};
use std::sync::Arc;
use std::time::Duration;

use russh::server::{Auth, Handler, Msg, PublicKeyOffer, Session, VerifiedPublicKey};
use russh::{Channel, ChannelId, ChannelWriteHalf};

use super::error::ChannelError;
use super::roster::{Person, Role};
use super::session::{self, Input, Outbox, Spec};
use super::ssh::INPUT_QUEUE;
use super::{Class, Live};
use crate::progress::StoreError;

/// One session channel.
struct Chan {
    write: Option<ChannelWriteHalf<Msg>>,
    cols: u16,
    rows: u16,
    term: Option<String>,
    no_color: Option<String>,
    colorterm: Option<String>,
    input: Option<SyncSender<Input>>,
    /// An instructor's status view: its input.
    status: Option<tokio::sync::mpsc::Sender<Vec<u8>>>,
}

/// One connection.
pub struct Conn {
    class: Arc<Class>,
    addr: String,
    user: String,
    person: Option<Person>,
    offered: usize,
    channels: HashMap<ChannelId, Chan>,
}

impl Conn {
    /// A connection from `addr`, before authentication.
    pub(super) fn new(class: Arc<Class>, addr: String) -> Conn {
        Conn {
            class,
            addr,
            user: String::new(),
            person: None,
            offered: 0,
            channels: HashMap::new(),
        }
    }
}

impl Drop for Conn {
    fn drop(&mut self) {
        match &self.person {
            Some(p) => self.class.log.line(
                "disconnect",
                &[
                    ("student", &p.id),
                    ("addr", &self.addr),
                    ("user", &self.user),
                ],
            ),
            None => {
                let reason = if self.offered == 0 {
                    "no public key offered".to_string()
                } else {
                    format!("unknown key ({} offered)", self.offered)
                };
                self.class.log.line(
                    "refuse",
                    &[
                        ("addr", &self.addr),
                        ("user", &self.user),
                        ("reason", &reason),
                    ],
                );
            }
        }
        // dropping the senders tells the sessions their client is gone
        self.channels.clear();
    }
}

fn clamp(v: u32) -> u16 {
    v.clamp(1, 1000) as u16
}

/// Sends `text` (with CR LF line ends) on the channel's stderr, then the exit status, then
/// closes it.
async fn say_and_close(write: ChannelWriteHalf<Msg>, text: String, status: u32, stderr: bool) {
    let text = text.replace('\n', "\r\n").replace("\r\r\n", "\r\n");
    let sent = if stderr {
        write.extended_data_bytes(1, text.into_bytes()).await
    } else {
        write.data_bytes(text.into_bytes()).await
    };
    if sent.is_ok() {
        let _ = write.exit_status(status).await;
        let _ = write.eof().await;
    }
    let _ = write.close().await;
}

/// Sends a session's frames as the client's window allows, then its exit status.
async fn writer(class: Arc<Class>, id: u64, write: ChannelWriteHalf<Msg>, out: Arc<Outbox>) {
    loop {
        let (bytes, finished) = out.pop();
        if !bytes.is_empty() {
            if write.data_bytes(bytes).await.is_err() {
                break;
            }
            continue;
        }
        if let Some(status) = finished {
            let _ = write.exit_status(status).await;
            let _ = write.eof().await;
            let _ = write.close().await;
            break;
        }
        out.wake.notified().await;
    }
    class.sessions().remove(&id);
}

impl Conn {
    fn chan(&mut self, id: ChannelId) -> Option<&mut Chan> {
        self.channels.get_mut(&id)
    }

    /// Starts a student's lab on the channel, within the limits.
    fn start_lab(&mut self, id: ChannelId, person: &Person) -> Result<(), ChannelError> {
        let class = Arc::clone(&self.class);
        let Some(chan) = self.channels.get_mut(&id) else {
            return Err(ChannelError::NoChannel);
        };
        let Some(write) = chan.write.take() else {
            return Err(ChannelError::Busy);
        };
        let sid = class.next_id();
        let refusal = {
            let mut live = class.sessions();
            let mine = live.values().filter(|l| l.student == person.id).count();
            if class.stopping.load(Ordering::SeqCst) {
                Some("the server is shutting down; try again in a minute".to_string())
            } else if live.len() >= class.limits.max_sessions {
                Some(format!(
                    "the server is full ({} sessions); try again later",
                    class.limits.max_sessions
                ))
            } else if mine >= class.limits.max_per_student {
                Some(format!(
                    "you already have {mine} lab sessions open (at most {}); close one first",
                    class.limits.max_per_student
                ))
            } else {
                live.insert(
                    sid,
                    Live {
                        student: person.id.clone(),
                    },
                );
                None
            }
        };
        if let Some(why) = refusal {
            class.log.line(
                "refuse",
                &[
                    ("student", &person.id),
                    ("addr", &self.addr),
                    ("reason", &why),
                ],
            );
            tokio::spawn(say_and_close(write, format!("{why}\n"), 1, true));
            return Ok(());
        }
        let (tx, rx) = sync_channel(INPUT_QUEUE);
        chan.input = Some(tx);
        let spec = Spec {
            id: sid,
            student: person.id.clone(),
            name: person.name.clone(),
            addr: self.addr.clone(),
            cols: chan.cols,
            rows: chan.rows,
            term: chan.term.clone(),
            no_color: chan.no_color.clone(),
            colorterm: chan.colorterm.clone(),
        };
        let out = Arc::new(Outbox::default());
        tokio::spawn(writer(Arc::clone(&class), sid, write, Arc::clone(&out)));
        class.log.line(
            "lab",
            &[
                ("student", &person.id),
                ("addr", &self.addr),
                ("session", &sid.to_string()),
                ("size", &format!("{}x{}", chan.cols, chan.rows)),
                ("term", chan.term.as_deref().unwrap_or("")),
            ],
        );
        let theirs = Arc::clone(&class);
        let started = std::thread::Builder::new()
            .name(format!("lab-{sid}"))
            .spawn(move || {
                let end = session::run(&theirs, &spec, &rx, &out);
                theirs.log.line(
                    "lab-end",
                    &[
                        ("student", &spec.student),
                        ("addr", &spec.addr),
                        ("session", &spec.id.to_string()),
                        ("reason", &end.to_string()),
                    ],
                );
            });
        if let Err(e) = started {
            class.sessions().remove(&sid);
            return Err(ChannelError::Thread(e));
        }
        Ok(())
    }

    /// An instructor's shell: the class's status, redrawn every 2 s; q quits.
    fn start_status(&mut self, id: ChannelId) -> Result<(), ChannelError> {
        let class = Arc::clone(&self.class);
        let Some(chan) = self.channels.get_mut(&id) else {
            return Err(ChannelError::NoChannel);
        };
        let Some(write) = chan.write.take() else {
            return Err(ChannelError::Busy);
        };
        let (tx, mut rx) = tokio::sync::mpsc::channel::<Vec<u8>>(16);
        chan.status = Some(tx);
        tokio::spawn(async move {
            let _ = write.data_bytes(&b"\x1b[?1049h\x1b[?25l"[..]).await;
            loop {
                let c = Arc::clone(&class);
                let text = tokio::task::spawn_blocking(move || {
                    c.store.presence().map_err(|e| e.to_string())
                })
                .await
                .map_err(|e| e.to_string())
                .and_then(|r| r)
                .map_or_else(
                    |e| format!("cannot read the status: {e}\n"),
                    |rows| super::status_text(&rows),
                );
                let screen = format!("\x1b[H\x1b[2J{}\nq quits; refreshed every 2 s\n", text)
                    .replace('\n', "\r\n");
                if write.data_bytes(screen.into_bytes()).await.is_err() {
                    return;
                }
                tokio::select! {
                    got = rx.recv() => match got {
                        Some(b) if b.iter().any(|&x| matches!(x, b'q' | 3 | 4)) => break,
                        Some(_) => {}
                        None => return,
                    },
                    _ = tokio::time::sleep(Duration::from_secs(2)) => {}
                }
            }
            let _ = write.data_bytes(&b"\x1b[?25h\x1b[?1049l"[..]).await;
            let _ = write.exit_status(0).await;
            let _ = write.eof().await;
            let _ = write.close().await;
        });
        Ok(())
    }
}

const ONLY: &str = "this server runs the suspension lab only: `ssh -p PORT HOST` opens your lab \
                    (it needs a terminal), `ssh -p PORT HOST progress` prints your progress";

impl Handler for Conn {
    type Error = russh::Error;

    async fn auth_publickey_offered(
        &mut self,
        user: &str,
        offer: PublicKeyOffer<'_>,
    ) -> Result<Auth, Self::Error> {
        self.user = user.chars().take(64).collect();
        self.offered += 1;
        Ok(if self.class.roster.who(offer.public_key).is_some() {
            Auth::Accept
        } else {
            Auth::reject()
        })
    }

    async fn auth_publickey(
        &mut self,
        user: &str,
        key: VerifiedPublicKey<'_>,
    ) -> Result<Auth, Self::Error> {
        self.user = user.chars().take(64).collect();
        match self.class.roster.who(key.public_key) {
            Some(p) => {
                self.person = Some(p.clone());
                let role = match p.role {
                    Role::Student => "student",
                    Role::Instructor => "instructor",
                };
                self.class.log.line(
                    "connect",
                    &[
                        ("student", &p.id),
                        ("role", role),
                        ("addr", &self.addr),
                        ("user", &self.user),
                    ],
                );
                Ok(Auth::Accept)
            }
            None => Ok(Auth::reject()),
        }
    }

    async fn channel_open_session(
        &mut self,
        channel: Channel<Msg>,
        reply: russh::server::ChannelOpenHandle,
        _session: &mut Session,
    ) -> Result<(), Self::Error> {
        if self.person.is_none() || self.channels.len() >= 4 {
            reply
                .reject(russh::ChannelOpenFailure::AdministrativelyProhibited)
                .await;
            return Ok(());
        }
        let id = channel.id();
        // what the client sends arrives through `data`; the read half is not needed
        let (read, write) = channel.split();
        drop(read);
        self.channels.insert(
            id,
            Chan {
                write: Some(write),
                cols: 80,
                rows: 24,
                term: None,
                no_color: None,
                colorterm: None,
                input: None,
                status: None,
            },
        );
        reply.accept().await;
        Ok(())
    }

    async fn channel_eof(
        &mut self,
        channel: ChannelId,
        _session: &mut Session,
    ) -> Result<(), Self::Error> {
        if let Some(c) = self.chan(channel) {
            c.input = None;
            c.status = None;
        }
        Ok(())
    }

    async fn channel_close(
        &mut self,
        channel: ChannelId,
        _session: &mut Session,
    ) -> Result<(), Self::Error> {
        self.channels.remove(&channel);
        Ok(())
    }

    async fn pty_request(
        &mut self,
        channel: ChannelId,
        term: &str,
        col_width: u32,
        row_height: u32,
        _pix_width: u32,
        _pix_height: u32,
        _modes: &[(russh::Pty, u32)],
        session: &mut Session,
    ) -> Result<(), Self::Error> {
        match self.chan(channel) {
            Some(c) => {
                c.cols = clamp(col_width);
                c.rows = clamp(row_height);
                c.term = Some(term.chars().take(64).collect());
                session.channel_success(channel)?;
            }
            None => session.channel_failure(channel)?,
        }
        Ok(())
    }

    async fn env_request(
        &mut self,
        channel: ChannelId,
        name: &str,
        value: &str,
        session: &mut Session,
    ) -> Result<(), Self::Error> {
        let value: String = value.chars().take(64).collect();
        let known = match (self.chan(channel), name) {
            (Some(c), "NO_COLOR") => {
                c.no_color = Some(value);
                true
            }
            (Some(c), "COLORTERM") => {
                c.colorterm = Some(value);
                true
            }
            (Some(c), "TERM") => {
                c.term = Some(value);
                true
            }
            _ => false,
        };
        if known {
            session.channel_success(channel)?;
        } else {
            session.channel_failure(channel)?;
        }
        Ok(())
    }

    async fn window_change_request(
        &mut self,
        channel: ChannelId,
        col_width: u32,
        row_height: u32,
        _pix_width: u32,
        _pix_height: u32,
        _session: &mut Session,
    ) -> Result<(), Self::Error> {
        let (cols, rows) = (clamp(col_width), clamp(row_height));
        if let Some(c) = self.chan(channel) {
            c.cols = cols;
            c.rows = rows;
            if let Some(tx) = c.input.clone() {
                send(tx, Input::Resize(cols, rows)).await;
            }
        }
        Ok(())
    }

    async fn shell_request(
        &mut self,
        channel: ChannelId,
        session: &mut Session,
    ) -> Result<(), Self::Error> {
        let Some(person) = self.person.clone() else {
            session.channel_failure(channel)?;
            return Ok(());
        };
        let started = match person.role {
            Role::Student => self.start_lab(channel, &person),
            Role::Instructor => self.start_status(channel),
        };
        match started {
            Ok(()) => session.channel_success(channel)?,
            Err(e) => {
                self.class.log.line(
                    "refuse",
                    &[
                        ("student", &person.id),
                        ("addr", &self.addr),
                        ("reason", &e.to_string()),
                    ],
                );
                session.channel_failure(channel)?;
            }
        }
        Ok(())
    }

    async fn exec_request(
        &mut self,
        channel: ChannelId,
        data: &[u8],
        session: &mut Session,
    ) -> Result<(), Self::Error> {
        let Some(person) = self.person.clone() else {
            session.channel_failure(channel)?;
            return Ok(());
        };
        let Some(write) = self.chan(channel).and_then(|c| c.write.take()) else {
            session.channel_failure(channel)?;
            return Ok(());
        };
        session.channel_success(channel)?;
        let command = String::from_utf8_lossy(data).trim().to_string();
        let class = Arc::clone(&self.class);
        let addr = self.addr.clone();
        tokio::spawn(async move {
            let c = Arc::clone(&class);
            let id = person.id.clone();
            let answer = match (command.as_str(), person.role) {
                ("progress", _) => {
                    let job = tokio::task::spawn_blocking(move || progress_json(&c, &id));
                    match job.await {
                        Ok(Ok(json)) => Ok(json),
                        Ok(Err(e)) => Err(format!("cannot read your progress: {e}")),
                        Err(e) => Err(format!("cannot read your progress: {e}")),
                    }
                }
                ("status", Role::Instructor) => {
                    let job = tokio::task::spawn_blocking(move || {
                        c.store.presence().map_err(|e| e.to_string())
                    });
                    match job.await {
                        Ok(Ok(rows)) => Ok(super::status_text(&rows).trim_end().to_string()),
                        Ok(Err(e)) => Err(format!("cannot read the status: {e}")),
                        Err(e) => Err(format!("cannot read the status: {e}")),
                    }
                }
                _ => {
                    class.log.line(
                        "refuse",
                        &[
                            ("student", &person.id),
                            ("addr", &addr),
                            (
                                "reason",
                                &format!("exec {:?}", command.chars().take(40).collect::<String>()),
                            ),
                        ],
                    );
                    Err(ONLY.to_string())
                }
            };
            match answer {
                Ok(text) => say_and_close(write, format!("{text}\n"), 0, false).await,
                Err(e) => say_and_close(write, format!("{e}\n"), 1, true).await,
            }
        });
        Ok(())
    }

    async fn subsystem_request(
        &mut self,
        channel: ChannelId,
        _name: &str,
        session: &mut Session,
    ) -> Result<(), Self::Error> {
        session.channel_failure(channel)?;
        Ok(())
    }

    async fn data(
        &mut self,
        channel: ChannelId,
        data: &[u8],
        _session: &mut Session,
    ) -> Result<(), Self::Error> {
        let Some(c) = self.chan(channel) else {
            return Ok(());
        };
        if let Some(tx) = c.input.clone() {
            send(tx, Input::Data(data.to_vec())).await;
        } else if let Some(tx) = c.status.clone() {
            let _ = tx.send(data.to_vec()).await;
        }
        Ok(())
    }
}

/// Queues an input for a session; when its queue is full the connection waits (and so
/// stops reading from the client) until there is room. A session that ended drops it.
async fn send(tx: SyncSender<Input>, mut input: Input) {
    loop {
        match tx.try_send(input) {
            Ok(()) => return,
            Err(TrySendError::Disconnected(_)) => return,
            Err(TrySendError::Full(back)) => {
                input = back;
                tokio::time::sleep(Duration::from_millis(2)).await;
            }
        }
    }
}

/// A student's progress as `suspension-lab progress --json` prints it.
fn progress_json(class: &Class, student: &str) -> Result<String, StoreError> {
    let key = class.pack.progress_key(student);
    let p = crate::progress::Progress::load(class.store.as_ref(), key.clone())?;
    let v = serde_json::json!({
        "format_version": crate::progress::PROGRESS_FORMAT_VERSION,
        "student": key.student,
        "pack": key.pack,
        "version": key.version,
        "variant": p.variant,
        "lessons": p.lessons,
        "events": p.events(),
    });
    Ok(v.to_string())
}
