// robofish firmware for the Arduino Uno: two HS-5646WP servos on pins 9 and 10.
// Boots disarmed at neutral; goes neutral and disarms when no valid frame arrives for 300 ms;
// E-STOP latches until ARM; every pulse is clamped to the limits below whatever the host sends;
// the AVR watchdog resets the board if the loop hangs. Protocol: docs/protocol.md.
//
// The servos are driven by Timer1's hardware PWM (servo_pwm.h), not the Servo library: the
// pulse edges come from the timer itself, 0.5 us resolution, no interrupt jitter.
#include <avr/wdt.h>
#include "robofish_protocol.h"
#include "servo_pwm.h"

#ifndef ROBOFISH_TEST_NARROW_LIMITS
static const robofish::Limits LIMITS[robofish::JOINTS] = {
    {900, 2100, 1500},  // joint 1, head-body, pin 9 (OC1A)
    {900, 2100, 1500},  // joint 2, body-tail, pin 10 (OC1B)
};
#else
// Test builds only: limits narrower than the shipped calibration, for the host's clamp.
static const robofish::Limits LIMITS[robofish::JOINTS] = {{1300, 1700, 1500}, {1300, 1700, 1500}};
#endif
// Telemetry at least every 100 ms, even without traffic. millis() sometimes steps by 2 ms, so
// the loop sends once 98 ms have passed to keep the promise.
static const uint32_t TELEMETRY_MS = 98;
// HELLO repeats this often until a host speaks (it may open the port after the reset).
static const uint32_t HELLO_MS = 500;
static uint32_t last_hello_ms = 0;

static robofish::Board board(LIMITS);
static uint16_t tx_seq = 0;
static uint32_t last_telemetry_ms = 0;
static uint16_t loop_time_us = 0;

// MCUSR as it was at reset, read before anything else runs. After a watchdog reset the watchdog
// stays enabled at its shortest period (16 ms), so it is switched off here, before the core's
// init() and the C++ constructors.
uint8_t reset_cause __attribute__((section(".noinit")));
void capture_reset_cause(void) __attribute__((naked, used, section(".init3")));
void capture_reset_cause(void) {
  reset_cause = MCUSR;
  MCUSR = 0;
  wdt_disable();
}

static void send_frame(const uint8_t* frame, size_t n) { Serial.write(frame, n); }

void setup() {
  servo_pwm::begin(LIMITS[0].neutral_us, LIMITS[1].neutral_us);
  if (reset_cause & _BV(WDRF)) board.note_watchdog_reset();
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
  servo_pwm::write(board.pulse(0), board.pulse(1));
#ifdef ROBOFISH_TEST_HANG
  // Test builds only: the loop hangs once armed, so the AVR watchdog has to reset the board.
  if (board.armed())
    for (;;) {
    }
#endif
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
