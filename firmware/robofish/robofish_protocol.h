// robofish serial protocol and board state machine, shared by the Arduino sketch and the host
// test (g++). Plain C++ with no Arduino dependencies: the sketch supplies time and the servos.
// See docs/protocol.md. Frames: COBS(packet) 0x00, packet = [version][type][seq lo][seq hi]
// [body...][crc lo][crc hi], CRC-16/CCITT-FALSE over everything before it.
#pragma once
#include <stddef.h>
#include <stdint.h>

namespace robofish {

static const uint8_t PROTOCOL_VERSION = 1;
static const uint8_t FIRMWARE_MAJOR = 1;
static const uint8_t FIRMWARE_MINOR = 0;
static const uint8_t JOINTS = 2;
static const size_t MAX_PACKET = 48;
static const size_t MAX_ENCODED = MAX_PACKET + MAX_PACKET / 254 + 1;
// No valid frame for this long: servos to neutral, disarmed.
static const uint32_t WATCHDOG_MS = 300;

enum MessageType : uint8_t {
  HELLO = 0x01,
  SETPOINT = 0x10,
  HEARTBEAT = 0x11,
  ARM = 0x12,
  DISARM = 0x13,
  ESTOP = 0x14,
  TELEMETRY = 0x20,
};

inline uint16_t crc16(const uint8_t* data, size_t n) {
  uint16_t crc = 0xFFFF;
  for (size_t i = 0; i < n; ++i) {
    crc ^= (uint16_t)data[i] << 8;
    for (int b = 0; b < 8; ++b) crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
  }
  return crc;
}

// Returns the decoded length, or 0 on malformed input.
inline size_t cobs_decode(const uint8_t* in, size_t n, uint8_t* out, size_t out_max) {
  size_t r = 0, w = 0;
  while (r < n) {
    uint8_t code = in[r++];
    if (code == 0) return 0;
    for (uint8_t i = 1; i < code; ++i) {
      if (r >= n || w >= out_max) return 0;
      out[w++] = in[r++];
    }
    if (code != 0xFF && r < n) {
      if (w >= out_max) return 0;
      out[w++] = 0;
    }
  }
  return w;
}

// Encodes n bytes; out needs n + n/254 + 1 bytes. Returns the encoded length (no delimiter).
inline size_t cobs_encode(const uint8_t* in, size_t n, uint8_t* out) {
  size_t code_at = 0, w = 1;
  uint8_t code = 1;
  for (size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
    } else {
      out[w++] = in[i];
      if (++code == 0xFF) {
        out[code_at] = code;
        code_at = w++;
        code = 1;
      }
    }
  }
  out[code_at] = code;
  return w;
}

struct Limits {
  uint16_t min_us, max_us, neutral_us;
};

// The board: framing, the safety state machine, clamping.
class Board {
 public:
  explicit Board(const Limits* limits) {
    for (uint8_t j = 0; j < JOINTS; ++j) {
      limits_[j] = limits[j];
      pulse_[j] = limits[j].neutral_us;
    }
  }

  // One byte from the serial line at time now_ms.
  void on_byte(uint8_t b, uint32_t now_ms) {
    if (b != 0) {
      if (skipping_) return;
      if (len_ >= MAX_ENCODED) {
        skipping_ = true;
        len_ = 0;
        ++rx_errors_;
        return;
      }
      buf_[len_++] = b;
      return;
    }
    if (skipping_ || len_ == 0) {
      skipping_ = false;
      len_ = 0;
      return;
    }
    uint8_t packet[MAX_PACKET];
    size_t n = cobs_decode(buf_, len_, packet, sizeof packet);
    len_ = 0;
    if (n < 6) {
      ++rx_errors_;
      return;
    }
    uint16_t crc = (uint16_t)(packet[n - 2] | (packet[n - 1] << 8));
    if (crc16(packet, n - 2) != crc || packet[0] != PROTOCOL_VERSION) {
      ++rx_errors_;
      return;
    }
    if (!handle(packet[1], packet + 4, n - 6)) {
      ++rx_errors_;
      return;
    }
    last_seq_ = (uint16_t)(packet[2] | (packet[3] << 8));
    last_valid_ms_ = now_ms;
    heard_ = true;
    reply_due_ = true;
  }

  // Call every loop: the receive watchdog. When it trips, a TELEMETRY is due at once, so a host
  // that comes back (or a listener on the line) learns of it without waiting for the next one.
  void tick(uint32_t now_ms) {
    if (heard_ && now_ms - last_valid_ms_ > WATCHDOG_MS) {
      if (armed_) watchdog_tripped_ = true;
      go_neutral();
      heard_ = false;
      reply_due_ = true;
    }
  }

  uint16_t pulse(uint8_t j) const { return pulse_[j]; }
  bool armed() const { return armed_; }
  bool estop_latched() const { return estop_; }
  bool watchdog_tripped() const { return watchdog_tripped_; }
  uint16_t rx_errors() const { return rx_errors_; }
  // A valid frame arrived within the watchdog period (the host is there).
  bool heard() const { return heard_; }
  // A valid frame arrived, or the watchdog tripped, since the last telemetry.
  bool reply_due() const { return reply_due_; }
  // The board came up from a reset by the AVR watchdog (its loop hung): reported in TELEMETRY
  // until the next ARM.
  void note_watchdog_reset() { watchdog_reset_ = true; }
  bool watchdog_reset() const { return watchdog_reset_; }

  // Encodes HELLO into out (delimiter included); returns its length.
  size_t hello(uint8_t* out, uint16_t seq) const {
    uint8_t body[4 + 6 * JOINTS] = {FIRMWARE_MAJOR, FIRMWARE_MINOR, PROTOCOL_VERSION, JOINTS};
    for (uint8_t j = 0; j < JOINTS; ++j) {
      put16(body + 4 + 6 * j, limits_[j].min_us);
      put16(body + 6 + 6 * j, limits_[j].max_us);
      put16(body + 8 + 6 * j, limits_[j].neutral_us);
    }
    return frame(out, HELLO, seq, body, sizeof body);
  }

  // Encodes TELEMETRY into out (delimiter included); returns its length.
  size_t telemetry(uint8_t* out, uint16_t seq, uint16_t loop_time_us) {
    uint8_t body[7 + 2 * JOINTS + 5];
    put16(body, last_seq_);
    body[2] = (uint8_t)echo_ms_;
    body[3] = (uint8_t)(echo_ms_ >> 8);
    body[4] = (uint8_t)(echo_ms_ >> 16);
    body[5] = (uint8_t)(echo_ms_ >> 24);
    body[6] = JOINTS;
    for (uint8_t j = 0; j < JOINTS; ++j) put16(body + 7 + 2 * j, pulse_[j]);
    uint8_t* tail = body + 7 + 2 * JOINTS;
    put16(tail, rx_errors_);
    tail[2] = (uint8_t)((armed_ ? 1 : 0) | (estop_ ? 2 : 0) | (watchdog_tripped_ ? 4 : 0) |
                        (watchdog_reset_ ? 8 : 0));
    put16(tail + 3, loop_time_us);
    reply_due_ = false;
    return frame(out, TELEMETRY, seq, body, sizeof body);
  }

 private:
  static void put16(uint8_t* p, uint16_t v) {
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
  }

  static size_t frame(uint8_t* out, uint8_t type, uint16_t seq, const uint8_t* body, size_t n) {
    uint8_t packet[MAX_PACKET];
    packet[0] = PROTOCOL_VERSION;
    packet[1] = type;
    put16(packet + 2, seq);
    for (size_t i = 0; i < n; ++i) packet[4 + i] = body[i];
    uint16_t crc = crc16(packet, 4 + n);
    put16(packet + 4 + n, crc);
    size_t len = cobs_encode(packet, 6 + n, out);
    out[len] = 0;
    return len + 1;
  }

  void go_neutral() {
    armed_ = false;
    for (uint8_t j = 0; j < JOINTS; ++j) pulse_[j] = limits_[j].neutral_us;
  }

  uint16_t clamp(uint8_t j, uint16_t v) const {
    if (v < limits_[j].min_us) return limits_[j].min_us;
    if (v > limits_[j].max_us) return limits_[j].max_us;
    return v;
  }

  // False for a body that does not fit its type.
  bool handle(uint8_t type, const uint8_t* b, size_t n) {
    switch (type) {
      case SETPOINT:
        if (n != 1 + 2 * (size_t)JOINTS || b[0] != JOINTS) return false;
        if (armed_)
          for (uint8_t j = 0; j < JOINTS; ++j) pulse_[j] = clamp(j, (uint16_t)(b[1 + 2 * j] | (b[2 + 2 * j] << 8)));
        return true;
      case HEARTBEAT:
        if (n != 4) return false;
        echo_ms_ = (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
        return true;
      case ARM:
        if (n != 0) return false;
        armed_ = true;
        estop_ = false;
        watchdog_tripped_ = false;
        watchdog_reset_ = false;
        return true;
      case DISARM:
        if (n != 0) return false;
        go_neutral();
        return true;
      case ESTOP:
        if (n != 0) return false;
        go_neutral();
        estop_ = true;
        return true;
      default:
        return false;
    }
  }

  Limits limits_[JOINTS];
  uint16_t pulse_[JOINTS];
  uint8_t buf_[MAX_ENCODED];
  size_t len_ = 0;
  bool skipping_ = false;
  bool armed_ = false;
  bool estop_ = false;
  bool watchdog_tripped_ = false;
  bool watchdog_reset_ = false;
  bool heard_ = false;
  bool reply_due_ = false;
  uint16_t rx_errors_ = 0;
  uint16_t last_seq_ = 0;
  uint32_t echo_ms_ = 0;
  uint32_t last_valid_ms_ = 0;
};

}  // namespace robofish
