//! The socket of the FRI 1.x client: bind, receive until a valid newer
//! measurement is pending (counting missed cycles while waiting, skipping
//! measurements queued behind a newer one), and send the answer.

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use taskframe_core::robot::RobotError;

use super::Fri1Client;
use crate::fri1::Measurement;

impl Fri1Client {
    /// Binds the UDP socket (once) and returns its address.
    pub fn bind(&mut self) -> std::io::Result<SocketAddr> {
        if self.sock.is_none() {
            let s = UdpSocket::bind((self.p.bind.as_str(), self.p.port))?;
            self.sock = Some(s);
        }
        self.sock.as_ref().map_or_else(
            || Err(std::io::Error::other("not bound")),
            |s| s.local_addr(),
        )
    }

    /// Receives until a valid newer measurement is pending (skipping the
    /// ones queued behind a newer one), counting missed cycles while
    /// waiting; fails after `connection_timeout_ms` without one.
    pub(super) fn receive(&mut self, give_up: Instant) -> Result<(), RobotError> {
        let slice = Duration::from_millis(self.p.receive_timeout_ms.max(1));
        loop {
            let Some(sock) = self.sock.as_ref() else {
                return Err(RobotError::NotStarted("kuka-fri"));
            };
            let now = Instant::now();
            if now >= give_up {
                // The controller's last word was OFF (one measurement, not
                // yet confirmed by a second) and then silence: it ended
                // the session (friClose), an orderly end, not a lost link.
                if self.pending_change.is_some_and(|(state, _)| state == 0) {
                    return Err(RobotError::SessionClosed(
                        "the controller ended the FRI 1.x session (OFF) and stopped sending".into(),
                    ));
                }
                return Err(RobotError::Connection(format!(
                    "no valid FRI 1.x measurement for {} ms (connection_timeout_ms)",
                    self.p.connection_timeout_ms
                )));
            }
            let wait = slice.min(give_up - now).max(Duration::from_micros(100));
            sock.set_read_timeout(Some(wait))
                .map_err(|e| RobotError::Connection(e.to_string()))?;
            match sock.recv_from(&mut self.rx) {
                Ok((n, from)) => {
                    let at = Instant::now();
                    let decoded = Measurement::decode(&self.rx[..n.min(self.rx.len())]);
                    if self.accept(decoded, from) {
                        self.rx_at = Some(at);
                        self.take_newest();
                        self.finish();
                        return Ok(());
                    }
                }
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    if self.started {
                        self.note_timeout();
                    }
                }
                // Interrupted, or the ICMP port unreachable of an earlier
                // send (the controller is not there yet).
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::Interrupted | ErrorKind::ConnectionRefused
                    ) => {}
                Err(e) => return Err(RobotError::Connection(e.to_string())),
            }
        }
    }

    /// Skips measurements queued behind the one just accepted (after a
    /// pause of the client): the newest is answered, the older ones are
    /// counted as `stale` (and as missed cycles by the sequence gap).
    pub(super) fn take_newest(&mut self) {
        let Some(sock) = self.sock.as_ref() else {
            return;
        };
        if sock.set_nonblocking(true).is_err() {
            return;
        }
        while let Some(sock) = self.sock.as_ref() {
            match sock.recv_from(&mut self.rx) {
                Ok((n, from)) => {
                    let decoded = Measurement::decode(&self.rx[..n.min(self.rx.len())]);
                    if self.accept(decoded, from) {
                        self.rx_at = Some(Instant::now());
                    }
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(_) => break,
            }
        }
        if let Some(sock) = self.sock.as_ref() {
            let _ = sock.set_nonblocking(false);
        }
    }

    pub(super) fn send(&mut self) -> Result<(), RobotError> {
        let (Some(sock), Some(peer)) = (self.sock.as_ref(), self.peer) else {
            return Err(RobotError::NotStarted("kuka-fri"));
        };
        let sent = crate::client::send_datagram(sock, peer, &self.tx)?;
        self.seq = self.seq.wrapping_add(1);
        if sent {
            self.counters.sent += 1;
        } else {
            // The controller misses this cycle's answer.
            self.counters.send_failed += 1;
            self.note_missed(1);
        }
        if let Some(t) = self.rx_at.take() {
            self.handling.record(t.elapsed());
        }
        self.have_msr = false;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::Fri1Params;
    use super::*;

    fn client_on_loopback() -> (Fri1Client, SocketAddr, UdpSocket) {
        let mut c = client(Fri1Params {
            receive_timeout_ms: 5,
            ..params()
        });
        let addr = c.bind().expect("bind 127.0.0.1:0");
        assert_eq!(c.bind().unwrap(), addr, "bound once");
        let ctrl = UdpSocket::bind("127.0.0.1:0").unwrap();
        (c, addr, ctrl)
    }

    /// A valid measurement ends the wait (its sender becomes the peer);
    /// garbage is dropped and the wait goes on until the give-up time,
    /// then fails naming `connection_timeout_ms`.
    #[test]
    fn receive_waits_for_a_valid_measurement() {
        let mut c = client(params());
        let soon = Instant::now() + Duration::from_millis(20);
        assert!(matches!(c.receive(soon), Err(RobotError::NotStarted(_))));
        let (mut c, addr, ctrl) = client_on_loopback();
        ctrl.send_to(&[0u8; 100], addr).unwrap();
        ctrl.send_to(&bytes(&msr(5, MON, JNT_IMP)), addr).unwrap();
        c.receive(Instant::now() + Duration::from_secs(5))
            .expect("the measurement");
        assert_eq!(c.peer, Some(ctrl.local_addr().unwrap()));
        assert_eq!(c.measurement().header.send_seq_count, 5);
        assert_eq!(c.counters().bad_datagrams, 1);
        let e = c
            .receive(Instant::now() + Duration::from_millis(30))
            .unwrap_err();
        assert!(matches!(e, RobotError::Connection(_)), "{e}");
        assert!(e.to_string().contains("connection_timeout_ms"), "{e}");
    }

    /// The controller's last word OFF (not yet confirmed by a second
    /// measurement) and then silence is the end of the session
    /// (friClose), not a lost link.
    #[test]
    fn off_then_silence_closes_the_session() {
        let (mut c, addr, ctrl) = client_on_loopback();
        for (seq, state) in [(1, CMD), (2, OFF)] {
            ctrl.send_to(&bytes(&msr(seq, state, JNT_IMP)), addr)
                .unwrap();
            c.receive(Instant::now() + Duration::from_secs(5)).unwrap();
        }
        let e = c
            .receive(Instant::now() + Duration::from_millis(30))
            .unwrap_err();
        assert!(matches!(e, RobotError::SessionClosed(_)), "{e}");
    }
}
