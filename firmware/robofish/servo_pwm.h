// Two servo pulses from Timer1's hardware PWM: pin 9 (OC1A) and pin 10 (OC1B) of the Uno.
//
// Fast PWM mode 14 (TOP = ICR1) with a prescaler of 8 counts 0.5 us per tick at 16 MHz; ICR1 =
// 39999 makes a 20 ms (50 Hz) frame. Each output goes high at the frame's start and low when the
// counter passes its compare register, so a pulse of p us is OCR1x = 2p - 1. The compare
// registers are double-buffered by the timer and take a new value only at the frame's start: a
// pulse is never cut or stretched by a write in the middle of it.
#pragma once
#include <avr/io.h>
#include <stdint.h>

namespace servo_pwm {

static const uint16_t TICKS_PER_US = 2;
static const uint16_t FRAME_TICKS = 40000;  // 20 ms

inline uint16_t ticks(uint16_t pulse_us) { return (uint16_t)(pulse_us * TICKS_PER_US - 1); }

// Starts both outputs at the given pulses. Timer1 is then this file's alone (the Arduino core
// uses Timer0 for millis() and micros()).
inline void begin(uint16_t pulse_a_us, uint16_t pulse_b_us) {
  TCCR1B = 0;  // stop the timer while it is set up
  TCCR1A = 0;
  TCNT1 = 0;
  ICR1 = FRAME_TICKS - 1;
  OCR1A = ticks(pulse_a_us);
  OCR1B = ticks(pulse_b_us);
  TCCR1A = _BV(COM1A1) | _BV(COM1B1) | _BV(WGM11);  // non-inverting on both outputs
  DDRB |= _BV(DDB1) | _BV(DDB2);                    // pins 9 and 10 as outputs
  TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);     // mode 14, clock / 8: running
}

// The pulses from the next frame on.
inline void write(uint16_t pulse_a_us, uint16_t pulse_b_us) {
  OCR1A = ticks(pulse_a_us);
  OCR1B = ticks(pulse_b_us);
}

}  // namespace servo_pwm
