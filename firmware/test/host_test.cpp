// Host test of the firmware's protocol header, compiled with g++ by the Rust test suite
// (tests/firmware.rs), which hands it frames made by the Rust encoder. Usage:
//   host_test VECTORS_FILE     (lines: NAME HEX)
// Prints the board's own HELLO and TELEMETRY frames as "HELLO <hex>" / "TELEMETRY <hex>" for
// the Rust side to decode, and ends with "N passed, M failed".
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>
#include "../robofish/robofish_protocol.h"

using namespace robofish;

static int passed = 0, failed = 0;
#define CHECK(cond)                                                   \
  do {                                                                \
    if (cond) {                                                       \
      ++passed;                                                       \
    } else {                                                          \
      ++failed;                                                       \
      std::printf("FAILED %s:%d: %s\n", __FILE__, __LINE__, #cond);   \
    }                                                                 \
  } while (0)

static std::vector<uint8_t> unhex(const std::string& s) {
  std::vector<uint8_t> out;
  for (size_t i = 0; i + 1 < s.size(); i += 2) out.push_back((uint8_t)std::stoul(s.substr(i, 2), nullptr, 16));
  return out;
}

static void hex_line(const char* name, const uint8_t* p, size_t n) {
  std::printf("%s ", name);
  for (size_t i = 0; i < n; ++i) std::printf("%02x", p[i]);
  std::printf("\n");
}

static void feed(Board& b, const std::vector<uint8_t>& bytes, uint32_t now) {
  for (uint8_t x : bytes) b.on_byte(x, now);
}

static const Limits LIMITS[JOINTS] = {{900, 2100, 1500}, {950, 2050, 1500}};

int main(int argc, char** argv) {
  if (argc != 2) {
    std::printf("usage: host_test VECTORS_FILE\n");
    return 2;
  }
  std::map<std::string, std::vector<uint8_t>> v;
  FILE* f = std::fopen(argv[1], "r");
  if (!f) {
    std::printf("cannot open %s\n", argv[1]);
    return 2;
  }
  char name[64], hex[512];
  while (std::fscanf(f, "%63s %511s", name, hex) == 2) v[name] = unhex(hex);
  std::fclose(f);

  // CRC-16/CCITT-FALSE check value.
  CHECK(crc16((const uint8_t*)"123456789", 9) == 0x29B1);

  // Every frame from the Rust encoder decodes: one delimiter, valid COBS, CRC and version.
  const std::map<std::string, uint8_t> types = {{"HELLO", HELLO}, {"SETPOINT", SETPOINT}, {"HEARTBEAT", HEARTBEAT},
                                                {"ARM", ARM},     {"DISARM", DISARM},     {"ESTOP", ESTOP},
                                                {"TELEMETRY", TELEMETRY}};
  for (const auto& kv : v) {
    if (kv.first == "GARBAGE") continue;
    const auto& bytes = kv.second;
    CHECK(!bytes.empty() && bytes.back() == 0);
    uint8_t packet[MAX_PACKET];
    size_t n = cobs_decode(bytes.data(), bytes.size() - 1, packet, sizeof packet);
    CHECK(n >= 6);
    if (n < 6) continue;
    CHECK(crc16(packet, n - 2) == (uint16_t)(packet[n - 2] | packet[n - 1] << 8));
    CHECK(packet[0] == PROTOCOL_VERSION);
    std::string prefix = kv.first.substr(0, kv.first.find('_'));
    CHECK(types.count(prefix) && types.at(prefix) == packet[1]);
    // And COBS re-encodes to the same bytes.
    uint8_t again[MAX_ENCODED + 1];
    size_t m = cobs_encode(packet, n, again);
    CHECK(m == bytes.size() - 1 && std::memcmp(again, bytes.data(), m) == 0);
  }

  Board b(LIMITS);
  // Boots disarmed at neutral; set-points are ignored until armed.
  CHECK(!b.armed() && b.pulse(0) == 1500 && b.pulse(1) == 1500 && !b.heard());
  feed(b, v["SETPOINT_1600_1400"], 0);
  CHECK(b.pulse(0) == 1500 && b.rx_errors() == 0);
  feed(b, v["ARM"], 10);
  CHECK(b.armed());
  feed(b, v["SETPOINT_1600_1400"], 20);
  CHECK(b.pulse(0) == 1600 && b.pulse(1) == 1400);
  // Clamped to the board's own limits whatever the host sends.
  feed(b, v["SETPOINT_2500_500"], 30);
  CHECK(b.pulse(0) == 2100 && b.pulse(1) == 950);
  feed(b, v["HEARTBEAT"], 40);
  // The watchdog: 300 ms without a valid frame goes neutral and disarms.
  b.tick(340);
  CHECK(b.armed() && b.pulse(0) == 2100);
  b.tick(341);
  CHECK(!b.armed() && b.pulse(0) == 1500 && b.pulse(1) == 1500 && b.watchdog_tripped());
  // E-STOP latches: set-points are ignored until an explicit ARM.
  feed(b, v["ARM"], 400);
  feed(b, v["ESTOP"], 410);
  CHECK(b.estop_latched() && !b.armed() && b.pulse(0) == 1500);
  feed(b, v["SETPOINT_1600_1400"], 420);
  CHECK(b.pulse(0) == 1500);
  feed(b, v["ARM"], 430);
  CHECK(b.armed() && !b.estop_latched());
  feed(b, v["DISARM"], 440);
  CHECK(!b.armed() && b.pulse(0) == 1500);
  // Garbage is counted and survived: the next valid frame after a delimiter decodes.
  uint16_t before = b.rx_errors();
  feed(b, v["GARBAGE"], 450);
  CHECK(b.rx_errors() > before);
  feed(b, v["ARM"], 460);
  CHECK(b.armed());
  // A corrupted frame (one flipped bit) is rejected.
  std::vector<uint8_t> bad = v["SETPOINT_1600_1400"];
  bad[3] ^= 0x10;
  before = b.rx_errors();
  feed(b, bad, 470);
  CHECK(b.rx_errors() == before + 1 && b.pulse(0) == 1500);

  feed(b, v["SETPOINT_1600_1400"], 480);
  feed(b, v["HEARTBEAT"], 490);
  uint8_t out[MAX_ENCODED + 1];
  size_t n = b.hello(out, 0);
  hex_line("HELLO", out, n);
  n = b.telemetry(out, 1, 412);
  hex_line("TELEMETRY", out, n);

  std::printf("%d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
