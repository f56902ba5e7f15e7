// robofish firmware for the Arduino Uno: two HS-5646WP servos on pins 9 and 10.
// Boots disarmed at neutral; goes neutral and disarms when no valid frame arrives for 300 ms;
// E-STOP latches until ARM; every pulse is clamped to the limits below whatever the host sends;
// the AVR watchdog resets the board if the loop hangs. Protocol: docs/protocol.md.
#include <Servo.h>
#include <avr/wdt.h>
#include "robofish_protocol.h"

static const robofish::Limits LIMITS[robofish::JOINTS] = {
    {900, 2100, 1500},  // joint 1, head-body
    {900, 2100, 1500},  // joint 2, body-tail
};
static const uint8_t PINS[robofish::JOINTS] = {9, 10};
// Telemetry at least this often, even without traffic.
static const uint32_t TELEMETRY_MS = 100;
// HELLO repeats this often until a host speaks (it may open the port after the reset).
static const uint32_t HELLO_MS = 500;
static uint32_t last_hello_ms = 0;

static robofish::Board board(LIMITS);
static Servo servos[robofish::JOINTS];
static uint16_t tx_seq = 0;
static uint32_t last_telemetry_ms = 0;
static uint16_t loop_time_us = 0;

static void send_frame(const uint8_t* frame, size_t n) { Serial.write(frame, n); }

void setup() {
  wdt_disable();
  for (uint8_t j = 0; j < robofish::JOINTS; ++j) {
    servos[j].attach(PINS[j]);
    servos[j].writeMicroseconds(board.pulse(j));
  }
  Serial.begin(115200);
  uint8_t out[robofish::MAX_ENCODED + 1];
  send_frame(out, board.hello(out, tx_seq++));
  wdt_enable(WDTO_250MS);
}

void loop() {
  uint32_t started = micros();
  wdt_reset();
  uint32_t now = millis();
  while (Serial.available() > 0) board.on_byte((uint8_t)Serial.read(), now);
  board.tick(now);
  for (uint8_t j = 0; j < robofish::JOINTS; ++j) servos[j].writeMicroseconds(board.pulse(j));
  if (!board.heard() && now - last_hello_ms >= HELLO_MS) {
    uint8_t out[robofish::MAX_ENCODED + 1];
    send_frame(out, board.hello(out, tx_seq++));
    last_hello_ms = now;
  }
  if (board.reply_due() || now - last_telemetry_ms >= TELEMETRY_MS) {
    uint8_t out[robofish::MAX_ENCODED + 1];
    send_frame(out, board.telemetry(out, tx_seq++, loop_time_us));
    last_telemetry_ms = now;
  }
  loop_time_us = (uint16_t)(micros() - started);
}
