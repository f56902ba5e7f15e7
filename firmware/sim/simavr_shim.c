// A small C face on simavr for robofish: one simulated ATmega328P at 16 MHz running an ELF, with
// UART0 fed byte by byte and every pin-9/pin-10 edge, every byte the board transmits and every
// reset reported as an event stamped with the simulated cycle. The Rust side (src/tank/avr/)
// owns the pseudo-terminal, the pacing to real time and the measurements; this file only runs
// the core and records what happens at its pins.
#include <simavr/avr_ioport.h>
#include <simavr/avr_timer.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_irq.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum rf_event_kind {
  RF_UART_TX = 0,  // value: the byte the board sent
  RF_PIN9 = 1,     // value: the new level of pin 9 (PB1, OC1A)
  RF_PIN10 = 2,    // value: the new level of pin 10 (PB2, OC1B)
  RF_RESET = 3,    // the core restarted at address 0 (the watchdog, or a jump to 0)
};

typedef struct {
  uint64_t cycle;
  uint32_t kind;
  uint32_t value;
} rf_event;

// One of Timer1's compare registers, double-buffered as the datasheet has it.
typedef struct {
  avr_io_addr_t low, high;     // OCR1xL, OCR1xH
  avr_io_write_t forward;      // simavr's own handler for the low byte
  void* forward_param;
  int pending;
  uint8_t pending_low, pending_high;
} ocr_buffer;

typedef struct {
  avr_t* avr;
  avr_timer_t* timer1;
  ocr_buffer ocr[2];
  int bottom_timer_armed;
  avr_irq_t* uart_in;
  int uart_xon;
  rf_event* events;
  size_t len, cap;
  uint16_t min_sp;
  int was_at_zero;
} rf_sim;

static void push_event(rf_sim* s, uint32_t kind, uint32_t value) {
  if (s->len == s->cap) {
    size_t cap = s->cap ? s->cap * 2 : 4096;
    rf_event* grown = realloc(s->events, cap * sizeof *grown);
    if (!grown) return;  // out of memory: the event is lost, the core keeps running
    s->events = grown;
    s->cap = cap;
  }
  s->events[s->len++] = (rf_event){s->avr->cycle, kind, value};
}

static void on_uart_out(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  push_event(param, RF_UART_TX, value & 0xFF);
}
static void on_xon(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  (void)value;
  ((rf_sim*)param)->uart_xon = 1;
}
static void on_xoff(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  (void)value;
  ((rf_sim*)param)->uart_xon = 0;
}
static void on_pin9(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  push_event(param, RF_PIN9, value & 1);
}
static void on_pin10(struct avr_irq_t* irq, uint32_t value, void* param) {
  (void)irq;
  push_event(param, RF_PIN10, value & 1);
}

// simavr 1.6 models Timer1 of the ATmega328P with two departures from the datasheet (section
// 15.9.3 and table 15-5) that matter to a servo driver, corrected here rather than worked around
// in the firmware:
//   - its mode table lists WGM 14 (fast PWM, TOP = ICR1) as phase-correct PWM, in which simavr
//     never re-reads OCR1x: the pulse width stayed at its first value whatever the firmware wrote;
//   - it applies an OCR1x write at once, where the hardware buffers it until BOTTOM (the frame's
//     start), so a write during a pulse would cut or stretch it in the simulation only.
// The fix: WGM 14 becomes fast PWM with TOP = ICR1 (as later simavr releases have it), and a
// write to OCR1xL is held and handed to simavr's own handler one cycle before the next BOTTOM.

void rf_sim_free(rf_sim* s);

static void apply_at_bottom(avr_t* avr, rf_sim* s) {
  for (int i = 0; i < 2; ++i) {
    ocr_buffer* b = &s->ocr[i];
    if (!b->pending) continue;
    b->pending = 0;
    avr->data[b->high] = b->pending_high;
    // simavr reconfigures only when it sees the value change; make sure it does.
    avr->data[b->low] = (uint8_t)~b->pending_low;
    b->forward(avr, b->low, b->pending_low, b->forward_param);
  }
}

static avr_cycle_count_t on_bottom(avr_t* avr, avr_cycle_count_t when, void* param) {
  (void)when;
  rf_sim* s = param;
  s->bottom_timer_armed = 0;
  apply_at_bottom(avr, s);
  return 0;
}

static void on_ocr_write(avr_t* avr, avr_io_addr_t addr, uint8_t v, void* param) {
  rf_sim* s = param;
  avr_timer_t* t = s->timer1;
  ocr_buffer* b = addr == s->ocr[0].low ? &s->ocr[0] : &s->ocr[1];
  b->pending = 1;
  b->pending_low = v;
  b->pending_high = avr->data[b->high];  // the CPU writes the high byte first
  if (t->tov_cycles == 0 || t->cs_div_value == 0) {
    // Stopped: the buffer and the register are one until the timer runs.
    apply_at_bottom(avr, s);
    return;
  }
  if (s->bottom_timer_armed) return;
  uint64_t bottom = t->tov_base + t->tov_cycles;
  while (bottom <= avr->cycle + 1) bottom += t->tov_cycles;
  avr_cycle_timer_register(avr, bottom - 1 - avr->cycle, on_bottom, s);
  s->bottom_timer_armed = 1;
}

static int fix_timer1(rf_sim* s) {
  avr_t* avr = s->avr;
  for (avr_io_t* io = avr->io_port; io; io = io->next) {
    if (io->kind && strcmp(io->kind, "timer") == 0 && ((avr_timer_t*)io)->name == '1')
      s->timer1 = (avr_timer_t*)io;
  }
  if (!s->timer1) return -1;
  s->timer1->wgm_op[14] = (avr_timer_wgm_t)AVR_TIMER_WGM_ICFASTPWM();
  for (int i = 0; i < 2; ++i) {
    ocr_buffer* b = &s->ocr[i];
    b->low = s->timer1->comp[i].r_ocr;
    b->high = s->timer1->comp[i].r_ocrh;
    b->forward = avr->io[AVR_DATA_TO_IO(b->low)].w.c;
    b->forward_param = avr->io[AVR_DATA_TO_IO(b->low)].w.param;
    if (!b->forward) return -1;
    avr->io[AVR_DATA_TO_IO(b->low)].w.c = on_ocr_write;
    avr->io[AVR_DATA_TO_IO(b->low)].w.param = s;
  }
  return 0;
}

static void quiet_logger(avr_t* avr, const int level, const char* format, va_list args) {
  (void)avr;
  (void)level;
  (void)format;
  (void)args;
}

// Loads the ELF into a fresh ATmega328P at 16 MHz. NULL with a message in err on failure.
rf_sim* rf_sim_new(const char* elf_path, char* err, size_t err_len) {
  elf_firmware_t fw;
  memset(&fw, 0, sizeof fw);
  avr_global_logger_set(quiet_logger);
  if (elf_read_firmware(elf_path, &fw) != 0) {
    snprintf(err, err_len, "cannot read the ELF %s", elf_path);
    return NULL;
  }
  avr_t* avr = avr_make_mcu_by_name("atmega328p");
  if (!avr) {
    snprintf(err, err_len, "simavr has no atmega328p");
    return NULL;
  }
  avr_init(avr);
  avr->log = LOG_NONE;
  fw.frequency = 16000000;
  avr_load_firmware(avr, &fw);
  avr->frequency = 16000000;

  rf_sim* s = calloc(1, sizeof *s);
  if (!s) {
    snprintf(err, err_len, "out of memory");
    avr_terminate(avr);
    return NULL;
  }
  s->avr = avr;
  s->uart_xon = 1;
  s->min_sp = avr->ramend;

  // No console echo of the UART, no sleeping while the firmware polls it.
  uint32_t flags = 0;
  avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
  s->uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                          on_uart_out, s);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON),
                          on_xon, s);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF),
                          on_xoff, s);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN1),
                          on_pin9, s);
  avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN2),
                          on_pin10, s);
  if (fix_timer1(s) != 0) {
    snprintf(err, err_len, "simavr's atmega328p has no Timer1 as expected");
    rf_sim_free(s);
    return NULL;
  }
  return s;
}

void rf_sim_free(rf_sim* s) {
  if (!s) return;
  avr_terminate(s->avr);
  free(s->events);
  free(s);
}

uint64_t rf_sim_cycle(const rf_sim* s) { return s->avr->cycle; }

// Runs instructions until the cycle count reaches until_cycle. Tracks the lowest stack pointer
// (the stack's peak) and restarts at address 0. Returns 0, or the core's state if it stopped
// (done or crashed).
int rf_sim_run_until(rf_sim* s, uint64_t until_cycle) {
  avr_t* avr = s->avr;
  while (avr->cycle < until_cycle) {
    int state = avr_run(avr);
    if (state == cpu_Done || state == cpu_Crashed) return state;
    uint16_t sp = (uint16_t)(avr->data[R_SPL] | (avr->data[R_SPH] << 8));
    if (sp < s->min_sp && sp > 0x100) s->min_sp = sp;
    if (avr->pc == 0) {
      if (!s->was_at_zero) {
        // A reset clears simavr's cycle timers, and the hardware's compare buffers.
        push_event(s, RF_RESET, 0);
        s->bottom_timer_armed = 0;
        s->ocr[0].pending = s->ocr[1].pending = 0;
      }
      s->was_at_zero = 1;
    } else {
      s->was_at_zero = 0;
    }
  }
  return 0;
}

// Whether the UART's receive FIFO takes another byte now.
int rf_sim_uart_ready(const rf_sim* s) { return s->uart_xon; }

void rf_sim_uart_push(rf_sim* s, uint8_t byte) { avr_raise_irq(s->uart_in, byte); }

// Moves up to max recorded events into out, oldest first; returns how many.
size_t rf_sim_drain(rf_sim* s, rf_event* out, size_t max) {
  size_t n = s->len < max ? s->len : max;
  memcpy(out, s->events, n * sizeof *out);
  memmove(s->events, s->events + n, (s->len - n) * sizeof *out);
  s->len -= n;
  return n;
}

// The lowest address the stack pointer has reached, and the top of RAM.
uint16_t rf_sim_min_sp(const rf_sim* s) { return s->min_sp; }
uint16_t rf_sim_ramend(const rf_sim* s) { return s->avr->ramend; }
