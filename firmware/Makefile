# Builds the robofish firmware for the Arduino Uno (ATmega328P, 16 MHz) from Debian's packages
# only: gcc-avr, avr-libc and arduino-core-avr. The flags are the Arduino IDE's own (its
# platform.txt for the Uno), so this build and the IDE's agree.
#
#   make -C firmware                 build/robofish.elf and .hex, then the flash and RAM use
#   make -C firmware BUILD=dir       build elsewhere (the tests build under target/)
#   make -C firmware tests           also the test builds: build/robofish-hang.elf, whose loop
#                                    hangs once armed (so the AVR watchdog must reset it), and
#                                    build/robofish-narrow.elf, whose limits are 1300-1700 us
#   make -C firmware flash PORT=/dev/ttyACM0   upload with avrdude, as the IDE does
#
# Flash use counts .text + .data (the initialised data are stored in flash); static RAM is
# .data + .bss + .noinit. The stack comes on top of the static RAM; its peak is measured by
# running this ELF in the simulated ATmega328P (see firmware/README.md).

ARDUINO_DIR ?= /usr/share/arduino/hardware/arduino/avr
BUILD ?= build
MCU = atmega328p
F_CPU = 16000000L
FLASH_BYTES = 32256   # 32 KB less the 512-byte bootloader (boards.txt: uno.upload.maximum_size)
RAM_BYTES = 2048
EXTRA_FLAGS ?=

CC = avr-gcc
CXX = avr-g++
AR = avr-gcc-ar
CORE = $(ARDUINO_DIR)/cores/arduino
VARIANT = $(ARDUINO_DIR)/variants/standard
# arduino-core-avr 1.8.7 with gcc-avr 5.4: WString.cpp needs DECIMAL_DIG, which that avr-libc
# does not define.
DEFS = -mmcu=$(MCU) -DF_CPU=$(F_CPU) -DARDUINO=10819 -DARDUINO_AVR_UNO -DARDUINO_ARCH_AVR \
       -DDECIMAL_DIG=17
INCLUDES = -I$(CORE) -I$(VARIANT) -Irobofish
CFLAGS = -c -g -Os -w -std=gnu11 -ffunction-sections -fdata-sections -flto -fno-fat-lto-objects
CXXFLAGS = -c -g -Os -std=gnu++11 -fpermissive -fno-exceptions -ffunction-sections \
           -fdata-sections -fno-threadsafe-statics -Wno-error=narrowing -flto
# The core is compiled quiet, as the IDE does (it is not ours to fix); the sketch is held to
# warnings as errors. (-w would silence -Wall whatever their order, so the two are kept apart.)
CORE_CXX_FLAGS = -w
SKETCH_FLAGS = -Wall -Wextra -Werror
LDFLAGS = -w -Os -g -flto -fuse-linker-plugin -Wl,--gc-sections -mmcu=$(MCU)

CORE_C = $(wildcard $(CORE)/*.c)
CORE_CPP = $(wildcard $(CORE)/*.cpp)
CORE_S = $(wildcard $(CORE)/*.S)
CORE_OBJ = $(patsubst $(CORE)/%,$(BUILD)/core/%.o,$(CORE_C) $(CORE_CPP) $(CORE_S))
SKETCH = robofish/robofish.ino
HEADERS = robofish/robofish_protocol.h robofish/servo_pwm.h

.PHONY: all tests size flash clean
all: $(BUILD)/robofish.hex size

tests: $(BUILD)/robofish-hang.elf $(BUILD)/robofish-narrow.elf

$(BUILD)/core/%.c.o: $(CORE)/%.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(DEFS) $(INCLUDES) $< -o $@
$(BUILD)/core/%.cpp.o: $(CORE)/%.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) $(CORE_CXX_FLAGS) $(DEFS) $(INCLUDES) $< -o $@
$(BUILD)/core/%.S.o: $(CORE)/%.S
	@mkdir -p $(dir $@)
	$(CC) -c -g -x assembler-with-cpp -flto $(DEFS) $(INCLUDES) $< -o $@
$(BUILD)/core.a: $(CORE_OBJ)
	rm -f $@
	$(AR) rcs $@ $^

# The IDE compiles a sketch as C++ with Arduino.h included first; so does this.
$(BUILD)/robofish.ino.o: $(SKETCH) $(HEADERS)
	@mkdir -p $(BUILD)
	$(CXX) $(CXXFLAGS) $(SKETCH_FLAGS) $(DEFS) $(EXTRA_FLAGS) $(INCLUDES) -x c++ -include Arduino.h $< -o $@
$(BUILD)/robofish-hang.ino.o: $(SKETCH) $(HEADERS)
	@mkdir -p $(BUILD)
	$(CXX) $(CXXFLAGS) $(SKETCH_FLAGS) $(DEFS) -DROBOFISH_TEST_HANG $(INCLUDES) -x c++ -include Arduino.h $< -o $@
$(BUILD)/robofish-narrow.ino.o: $(SKETCH) $(HEADERS)
	@mkdir -p $(BUILD)
	$(CXX) $(CXXFLAGS) $(SKETCH_FLAGS) $(DEFS) -DROBOFISH_TEST_NARROW_LIMITS $(INCLUDES) -x c++ -include Arduino.h $< -o $@

$(BUILD)/%.elf: $(BUILD)/%.ino.o $(BUILD)/core.a
	$(CC) $(LDFLAGS) -o $@ $< $(BUILD)/core.a -L$(BUILD) -lm
$(BUILD)/%.hex: $(BUILD)/%.elf
	avr-objcopy -O ihex -R .eeprom $< $@

size: $(BUILD)/robofish.elf
	@avr-size -A $< | awk -v flash=$(FLASH_BYTES) -v ram=$(RAM_BYTES) ' \
	  $$1 == ".text" || $$1 == ".data" { f += $$2 } \
	  $$1 == ".data" || $$1 == ".bss" || $$1 == ".noinit" { r += $$2 } \
	  END { printf "flash %d of %d bytes (%.1f %%)\nstatic RAM %d of %d bytes (%.1f %%), before the stack\n", \
	        f, flash, 100 * f / flash, r, ram, 100 * r / ram }'

flash: $(BUILD)/robofish.hex
	avrdude -p $(MCU) -c arduino -P $(PORT) -b 115200 -D -U flash:w:$<:i

clean:
	rm -rf $(BUILD)
