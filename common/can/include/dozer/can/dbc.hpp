// A small reader for the subset of Vector DBC syntax that config/can/dozer.dbc uses: BU_, BO_,
// SG_ (non-multiplexed), CM_, BA_DEF_/BA_ (integer/float/string attribute values) and VAL_.
// For tests and tools only (it allocates and throws std::runtime_error with the line number).
// Identifiers are returned as in the file: extended ids keep bit 31 set (the DBC convention);
// use DbcMessage::can_id() for the 29-bit identifier.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace dozer::can::dbc {

struct Signal {
  std::string name;
  int start_bit = 0;          ///< as written: Intel = LSB position
  int length = 0;             ///< [bits]
  bool little_endian = true;  ///< @1 (Intel) vs @0 (Motorola)
  bool is_signed = false;     ///< '-' vs '+'
  double factor = 1.0;
  double offset = 0.0;
  double min = 0.0;
  double max = 0.0;
  std::string unit;
  std::vector<std::string> receivers;
  std::string comment;
  std::map<int64_t, std::string> value_names;  ///< VAL_
};

struct Message {
  uint32_t dbc_id = 0;  ///< as written (bit 31 set for extended frames)
  std::string name;
  int dlc = 0;
  std::string sender;
  std::vector<Signal> signals;
  std::string comment;
  std::map<std::string, std::string> attributes;  ///< BA_ "Name" BO_ id value, value as text

  bool extended() const { return (dbc_id & 0x80000000u) != 0; }
  uint32_t can_id() const { return dbc_id & 0x1FFFFFFFu; }
  const Signal* signal(std::string_view n) const;
};

struct Database {
  std::string version;
  std::vector<std::string> nodes;
  std::vector<Message> messages;
  std::map<std::string, std::string> node_comments;
  std::map<std::string, std::string> attribute_defaults;  ///< BA_DEF_DEF_
  std::map<std::string, std::map<std::string, std::string>>
      node_attributes;  ///< node → name → value

  const Message* message(std::string_view name) const;
  const Message* message_by_can_id(uint32_t can_id) const;
};

Database parse(std::string_view text);
Database parse_file(const std::string& path);

}  // namespace dozer::can::dbc
