//! The UDP receiver on loopback: what arrives equals decoding the same bytes directly; losses,
//! late and malformed datagrams are counted; an idle socket ends the stream.

mod common;

use std::net::{SocketAddr, UdpSocket};
use std::time::Duration;

use octopath_lidar::{
    AssemblerConfig, Decoder, DecoderConfig, Next, Receiver, ReceiverConfig, Revolution,
    ScanAssembler, SequenceTracker, StreamEnd,
};

fn assembler() -> ScanAssembler {
    let decoder = Decoder::new(common::calibration(), DecoderConfig::default()).unwrap();
    let config = AssemblerConfig {
        emit_partial: true,
        ..AssemblerConfig::default()
    };
    ScanAssembler::new(decoder, config).unwrap()
}

fn receiver(idle_ms: u64) -> Receiver {
    let config = ReceiverConfig {
        bind: SocketAddr::from(([127, 0, 0, 1], 0)),
        idle_timeout: Duration::from_millis(idle_ms),
        queue: 64,
        ..ReceiverConfig::default()
    };
    Receiver::bind(assembler(), config).unwrap()
}

fn numbered(payload: &[u8], seq: u32) -> Vec<u8> {
    let mut p = payload[..1262].to_vec();
    p.extend_from_slice(&seq.to_le_bytes());
    p
}

/// Sends with a short pause every 32 datagrams (loopback buffers are finite).
fn send_all(to: SocketAddr, datagrams: &[Vec<u8>]) {
    let s = UdpSocket::bind("127.0.0.1:0").unwrap();
    for (i, d) in datagrams.iter().enumerate() {
        s.send_to(d, to).unwrap();
        if i % 32 == 31 {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

fn drain(rx: &Receiver) -> (Vec<Revolution>, StreamEnd) {
    let mut out = Vec::new();
    loop {
        match rx.next(Some(Duration::from_secs(10))) {
            Next::Revolution(r) => {
                assert!(r.first_arrival <= r.completed_arrival);
                out.push(r.revolution);
            }
            Next::Ended(end) => return (out, end),
            Next::Pending => panic!("no end within 10 s"),
        }
    }
}

fn direct(datagrams: &[Vec<u8>]) -> Vec<Revolution> {
    let mut asm = assembler();
    for d in datagrams {
        let _ = asm.push_bytes(d);
    }
    asm.finish();
    std::iter::from_fn(|| asm.pop_revolution()).collect()
}

#[test]
fn loopback_equals_direct_decoding() {
    let packets: Vec<Vec<u8>> = common::fixture_packets()
        .iter()
        .enumerate()
        .map(|(i, p)| numbered(p, i as u32 + 1))
        .collect();
    let rx = receiver(300);
    send_all(rx.local_addr(), &packets);
    let (got, end) = drain(&rx);
    assert_eq!(end, StreamEnd::IdleTimeout);
    assert_eq!(got, direct(&packets));
    let s = rx.stats();
    assert_eq!(s.datagrams, packets.len() as u64);
    assert_eq!(s.sequence.numbered, packets.len() as u64);
    assert_eq!((s.sequence.lost, s.sequence.out_of_order), (0, 0));
    assert_eq!(s.decode.packets_accepted, packets.len() as u64);
}

#[test]
fn malformed_datagrams_are_counted_and_skipped() {
    let mut packets = common::fixture_packets();
    let good = packets.clone();
    packets.insert(10, vec![0u8; 7]);
    packets.insert(50, vec![0xAB; 1262]);
    packets.insert(90, Vec::new());
    let rx = receiver(300);
    send_all(rx.local_addr(), &packets);
    let (got, _) = drain(&rx);
    assert_eq!(got, direct(&good));
    let s = rx.stats();
    assert_eq!(s.datagrams, packets.len() as u64);
    assert_eq!(s.decode.packets_rejected(), 3);
    assert_eq!(s.decode.rejected_length, 2);
    assert_eq!(s.decode.rejected_block_marker, 1);
}

#[test]
fn stop_ends_the_stream_and_an_idle_socket_times_out() {
    let rx = receiver(60_000);
    assert_eq!(rx.next(Some(Duration::from_millis(30))), Next::Pending);
    rx.stop();
    assert_eq!(rx.next(None), Next::Ended(StreamEnd::Stopped));
    rx.stop(); // twice is harmless
    let rx = receiver(50);
    assert_eq!(rx.next(None), Next::Ended(StreamEnd::IdleTimeout));
}

#[test]
fn bad_settings_and_busy_ports_are_errors() {
    let config = ReceiverConfig {
        bind: SocketAddr::from(([127, 0, 0, 1], 0)),
        queue: 0,
        ..ReceiverConfig::default()
    };
    assert!(Receiver::bind(assembler(), config).is_err());
    let first = receiver(1000);
    let busy = ReceiverConfig {
        bind: first.local_addr(),
        ..ReceiverConfig::default()
    };
    let err = Receiver::bind(assembler(), busy).unwrap_err();
    assert!(err.to_string().contains("cannot receive"), "{err}");
}

#[test]
fn sequence_numbers_count_losses_late_arrivals_and_restarts() {
    let mut t = SequenceTracker::default();
    for s in [1, 2, 5, 3, 6, 6, u32::MAX - 1] {
        t.see(s);
    }
    let c = t.counts();
    // 5 after 2 skips 3 and 4; 3 comes late; 6 twice; then a jump of ~4e9 (a wrap of -8): late.
    assert_eq!(
        (c.numbered, c.lost, c.out_of_order, c.duplicates),
        (7, 0, 2, 1)
    );
    let mut w = SequenceTracker::default();
    for s in [u32::MAX - 1, u32::MAX, 0, 2] {
        w.see(s);
    }
    assert_eq!((w.counts().lost, w.counts().out_of_order), (1, 0));
    assert_eq!(
        (w.counts().first, w.counts().highest),
        (Some(u32::MAX - 1), Some(2))
    );
    let mut r = SequenceTracker::default();
    for s in [10, 5_000_000, 5_000_001] {
        r.see(s);
    }
    assert_eq!((r.counts().restarts, r.counts().lost), (1, 0));
    assert_eq!(
        (r.counts().first, r.counts().highest),
        (Some(5_000_000), Some(5_000_001))
    );
}

#[test]
fn a_full_queue_drops_the_oldest_revolutions_and_counts_them() {
    // The fixture twice over: several revolutions (partial ones kept) complete while nobody
    // takes them from a queue of one.
    let fixture = common::fixture_packets();
    let packets: Vec<Vec<u8>> = fixture.iter().chain(fixture.iter()).cloned().collect();
    let want = direct(&packets);
    assert!(want.len() >= 3, "{} revolutions", want.len());
    let config = ReceiverConfig {
        bind: SocketAddr::from(([127, 0, 0, 1], 0)),
        idle_timeout: Duration::from_millis(300),
        queue: 1,
        ..ReceiverConfig::default()
    };
    let rx = Receiver::bind(assembler(), config).unwrap();
    send_all(rx.local_addr(), &packets);
    while rx.ended().is_none() {
        std::thread::sleep(Duration::from_millis(20));
    }
    let (got, _) = drain(&rx);
    let s = rx.stats();
    assert_eq!(got.last(), want.last());
    assert_eq!(got.len(), 1);
    assert_eq!(s.revolutions, want.len() as u64);
    assert_eq!(s.revolutions_dropped, want.len() as u64 - 1);
}
