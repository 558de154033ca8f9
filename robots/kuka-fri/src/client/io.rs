//! The socket of the Sunrise client: bind, receive with timeouts (each
//! `receive_timeout_ms` slice without a message counts the periods it spans
//! as missed), and sending one answer datagram.

use std::io::ErrorKind;
use std::net::{SocketAddr, UdpSocket};
use std::time::{Duration, Instant};

use taskframe_core::robot::RobotError;

use super::FriClient;

/// Sends one answer datagram: `Ok(true)` when sent. A datagram the socket
/// could not take now, or an ICMP "port unreachable" of an earlier one, is
/// `Ok(false)`: a missed cycle for the controller (the caller counts it),
/// not an error of the run; other errors are.
pub(crate) fn send_datagram(
    sock: &UdpSocket,
    peer: SocketAddr,
    bytes: &[u8],
) -> Result<bool, RobotError> {
    match sock.send_to(bytes, peer) {
        Ok(n) => Ok(n == bytes.len()),
        Err(e)
            if matches!(
                e.kind(),
                ErrorKind::WouldBlock | ErrorKind::ConnectionRefused | ErrorKind::Interrupted
            ) =>
        {
            Ok(false)
        }
        Err(e) => Err(RobotError::Connection(e.to_string())),
    }
}

impl FriClient {
    /// Binds the UDP socket (if not yet bound) and returns its address; use
    /// port 0 for an ephemeral port (tests).
    pub fn bind(&mut self) -> std::io::Result<SocketAddr> {
        if let Some(s) = &self.socket {
            return s.local_addr();
        }
        let s = UdpSocket::bind((self.p.bind.as_str(), self.p.port))?;
        let a = s.local_addr()?;
        self.socket = Some(s);
        Ok(a)
    }

    /// Receives until an answer is due; returns the state of that message.
    pub(super) fn receive(&mut self) -> Result<(), RobotError> {
        let slice = Duration::from_millis(self.p.receive_timeout_ms as u64);
        let give_up = Instant::now() + Duration::from_millis(self.p.connection_timeout_ms as u64);
        let slice_cycles = (self.p.receive_timeout_ms / self.p.send_period_ms).max(1);
        loop {
            let Some(sock) = &self.socket else {
                return Err(RobotError::NotStarted("kuka-fri"));
            };
            let now = Instant::now();
            if now >= give_up {
                return Err(RobotError::Connection(format!(
                    "no valid FRI message for {} ms (connection_timeout_ms)",
                    self.p.connection_timeout_ms
                )));
            }
            let wait = slice.min(give_up - now).max(Duration::from_micros(100));
            sock.set_read_timeout(Some(wait))
                .map_err(|e| RobotError::Connection(e.to_string()))?;
            let (n, from) = match sock.recv_from(&mut self.rx) {
                Ok(v) => v,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    if self.last_ctrl_seq.is_some() {
                        self.note_missed(slice_cycles);
                        self.timeout_missed = self.timeout_missed.saturating_add(slice_cycles);
                    }
                    continue;
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                // ICMP port unreachable of an earlier send (Linux reports it
                // on the next receive): the controller is not there yet.
                Err(e) if e.kind() == ErrorKind::ConnectionRefused => continue,
                Err(e) => return Err(RobotError::Connection(e.to_string())),
            };
            self.rx_at = Some(Instant::now());
            let rx = std::mem::take(&mut self.rx);
            let r = self.handle_datagram(&rx[..n.min(rx.len())], from);
            self.rx = rx;
            if r? {
                return Ok(());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::{client, params, Msg, COMMANDING_ACTIVE, MONITORING_READY};
    use super::*;
    use crate::wire::WireFormat;

    fn loopback() -> UdpSocket {
        UdpSocket::bind("127.0.0.1:0").expect("bind 127.0.0.1:0")
    }

    /// A datagram the socket takes is `Ok(true)` and arrives unchanged; a
    /// send to a port nobody listens on is never an error of the run
    /// (`Ok`: at most a missed cycle).
    #[test]
    fn send_datagram_sends_or_reports_a_missed_cycle() {
        let (a, b) = (loopback(), loopback());
        let to = b.local_addr().unwrap();
        assert_eq!(send_datagram(&a, to, &[1, 2, 3]).ok(), Some(true));
        b.set_read_timeout(Some(Duration::from_secs(2))).unwrap();
        let mut buf = [0u8; 16];
        let (n, from) = b.recv_from(&mut buf).expect("arrives");
        assert_eq!(&buf[..n], &[1, 2, 3]);
        assert_eq!(from, a.local_addr().unwrap());
        let gone = {
            let s = loopback();
            s.local_addr().unwrap()
        };
        for _ in 0..3 {
            assert!(send_datagram(&a, gone, &[0; 8]).is_ok());
        }
    }

    /// `bind` binds once (the same address on a second call); port 0 is
    /// ephemeral.
    #[test]
    fn bind_is_idempotent() {
        let mut c = client(params());
        let a = c.bind().expect("binds");
        assert_eq!(a.ip(), std::net::Ipv4Addr::LOCALHOST);
        assert_ne!(a.port(), 0);
        assert_eq!(c.bind().expect("bound"), a);
    }

    /// Without a socket `receive` is `NotStarted`; a message from the
    /// controller completes the cycle and its sender becomes the peer.
    #[test]
    fn receive_takes_the_controllers_message() {
        let mut c = client(params());
        assert!(matches!(c.receive(), Err(RobotError::NotStarted(_))));
        let addr = c.bind().unwrap();
        let ctrl = loopback();
        ctrl.send_to(
            &Msg::new(7, MONITORING_READY).datagram(WireFormat::Sdk115),
            addr,
        )
        .unwrap();
        c.receive().expect("a valid message");
        assert_eq!(c.peer, Some(ctrl.local_addr().unwrap()));
        assert_eq!(c.last_ctrl_seq, Some(7));
        assert!(c.reply_due);
        assert_eq!(c.counters().received, 1);
    }

    /// Each `receive_timeout_ms` slice without a message counts
    /// `receive_timeout_ms / send_period_ms` missed cycles (5 here), and
    /// after `connection_timeout_ms` the cycle fails naming that key;
    /// before the first message nothing is counted as missed.
    #[test]
    fn timeouts_count_the_periods_they_span() {
        let mut c = client(super::super::FriParams {
            receive_timeout_ms: 5,
            connection_timeout_ms: 40,
            max_missed: 10,
            ..params()
        });
        c.bind().unwrap();
        let e = c.receive().unwrap_err();
        assert_eq!(c.counters().missed, 0, "nothing missed before the session");
        assert!(e.to_string().contains("connection_timeout_ms"), "{e}");
        c.handle_datagram(
            &Msg::new(1, COMMANDING_ACTIVE).datagram(WireFormat::Sdk115),
            super::super::test_util::from(),
        )
        .unwrap();
        let e = c.receive().unwrap_err();
        assert!(matches!(e, RobotError::Connection(_)), "{e}");
        let missed = c.counters().missed;
        assert!(missed >= 5 && missed.is_multiple_of(5), "{missed}");
        assert_eq!(u64::from(c.timeout_missed), missed);
        // 10 missed cycles (two slices) engage the hold once.
        if missed >= 10 {
            assert_eq!(c.counters().holds, 1);
            assert!(c.guard.holding());
        }
    }
}
