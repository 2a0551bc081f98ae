#pragma once

#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "api/validate.h"

namespace utcell::api {

/// The members of one JSON object of a request (a "block": scan, cell,
/// ultrasound, ...) as a table, each member written once: how it is
/// validated and decoded into the typed value T, how T encodes it back (the
/// canonical spec, every default filled in), and its JSON Schema for the
/// OpenAPI document. Decoding, encoding and the schema come from the same
/// table, so they cannot drift apart.
///
/// Decode records every problem in the Validator with its JSON Pointer (RFC
/// 6901) and leaves a member it could not read at T's default; unknown members
/// are refused. A member absent from the request keeps the value of the T it
/// decodes into (its default).
template <class T>
class SpecCodec {
 public:
  /// One member. `decode` is called only when the member is present; it
  /// validates it at `pointer` and stores it in `out`. `encode` gives the
  /// member's canonical value, or null to leave it out (an optional member
  /// that is not set).
  struct Member {
    std::string name;
    nlohmann::json schema;
    bool required = false;
    std::function<void(Validator& v, const std::string& pointer, T& out)>
        decode;
    std::function<nlohmann::json(const T& value)> encode;
  };

  explicit SpecCodec(std::string description)
      : description_(std::move(description)) {}

  /// A number member; `unit` ("mm", "us", ...) goes into the schema
  /// (`x-unit` and the description).
  SpecCodec& Number(std::string name, double T::*field, NumberRule rule,
                    std::string unit, std::string doc, double example,
                    bool required = false) {
    Member m{std::move(name), NumberSchema(rule, unit, std::move(doc), example),
             required};
    m.decode = [field, rule](Validator& v, const std::string& p, T& out) {
      if (auto x = v.Number(p, rule)) out.*field = *x;
    };
    m.encode = [field](const T& t) { return nlohmann::json(t.*field); };
    members_.push_back(std::move(m));
    return *this;
  }

  /// A number member held one level down: `field` of the value `inner`
  /// of T (e.g. a ScanSpec's raster.step_pitch_mm), a member of T's block
  /// all the same.
  template <class S>
  SpecCodec& Number(std::string name, S T::*inner, double S::*field,
                    NumberRule rule, std::string unit, std::string doc,
                    double example, bool required = false) {
    Member m{std::move(name), NumberSchema(rule, unit, std::move(doc), example),
             required};
    m.decode = [inner, field, rule](Validator& v, const std::string& p,
                                    T& out) {
      if (auto x = v.Number(p, rule)) (out.*inner).*field = *x;
    };
    m.encode = [inner, field](const T& t) {
      return nlohmann::json((t.*inner).*field);
    };
    members_.push_back(std::move(m));
    return *this;
  }

  /// A number member that may be left out (no default: the engine decides).
  SpecCodec& OptionalNumber(std::string name, std::optional<double> T::*field,
                            NumberRule rule, std::string unit, std::string doc,
                            double example) {
    Member m{std::move(name), NumberSchema(rule, unit, std::move(doc), example),
             false};
    m.decode = [field, rule](Validator& v, const std::string& p, T& out) {
      if (auto x = v.Number(p, rule)) out.*field = *x;
    };
    m.encode = [field](const T& t) {
      return (t.*field) ? nlohmann::json(*(t.*field)) : nlohmann::json();
    };
    members_.push_back(std::move(m));
    return *this;
  }

  /// A string member of at most `max_length` bytes.
  SpecCodec& String(std::string name, std::string T::*field, std::string doc,
                    std::string example, bool required = false,
                    size_t max_length = 1024) {
    Member m{std::move(name),
             {{"type", "string"},
              {"maxLength", max_length},
              {"description", std::move(doc)},
              {"examples", {example}}},
             required};
    m.decode = [field, max_length](Validator& v, const std::string& p, T& out) {
      if (auto s = v.String(p, true, max_length)) out.*field = *s;
    };
    m.encode = [field](const T& t) { return nlohmann::json(t.*field); };
    members_.push_back(std::move(m));
    return *this;
  }

  /// A boolean member.
  SpecCodec& Bool(std::string name, bool T::*field, std::string doc) {
    Member m{std::move(name),
             {{"type", "boolean"}, {"description", std::move(doc)}},
             false};
    m.decode = [field](Validator& v, const std::string& p, T& out) {
      if (auto b = v.Bool(p)) out.*field = *b;
    };
    m.encode = [field](const T& t) { return nlohmann::json(t.*field); };
    members_.push_back(std::move(m));
    return *this;
  }

  /// A member that is one of a set of names, each standing for a value of
  /// `E`.
  template <class E>
  SpecCodec& Enum(std::string name, E T::*field,
                  std::vector<std::pair<std::string, E>> choices,
                  std::string doc) {
    nlohmann::json names = nlohmann::json::array();
    for (const auto& [n, unused] : choices) names.push_back(n);
    Member m{
        std::move(name),
        {{"type", "string"}, {"enum", names}, {"description", std::move(doc)}},
        false};
    m.decode = [field, choices](Validator& v, const std::string& p, T& out) {
      auto s = v.String(p);
      if (!s) return;
      for (const auto& [n, value] : choices) {
        if (*s == n) {
          out.*field = value;
          return;
        }
      }
      std::string list;
      for (const auto& [n, unused] : choices)
        list += (list.empty() ? "" : ", ") + n;
      v.Error(p, "must be one of " + list + ", got '" + *s + "'");
    };
    m.encode = [field, choices](const T& t) {
      for (const auto& [n, value] : choices)
        if (value == t.*field) return nlohmann::json(n);
      return nlohmann::json();
    };
    members_.push_back(std::move(m));
    return *this;
  }

  /// A nested block, decoded by `codec` into the member `field` (of T or of
  /// a base of T). The table refers to `codec`, which must outlive it (the
  /// job specs' tables are built once and live for the process).
  template <class U, class Owner>
  SpecCodec& Object(std::string name, U Owner::*field,
                    const SpecCodec<U>& codec, bool required = false) {
    static_assert(std::is_base_of_v<Owner, T>);
    Member m{std::move(name), codec.Schema(), required};
    m.decode = [field, &codec](Validator& v, const std::string& p, T& out) {
      codec.DecodeInto(v, p, out.*field);
    };
    m.encode = [field, &codec](const T& t) { return codec.Encode(t.*field); };
    members_.push_back(std::move(m));
    return *this;
  }

  /// A member with its own rules (a number or a keyword, a pair, ...).
  SpecCodec& Custom(Member member) {
    members_.push_back(std::move(member));
    return *this;
  }

  /// A member that is accepted (and validated by `check`) but not part of
  /// this block's value: e.g. a scan request's blocks resent as a plan.
  SpecCodec& Ignored(
      std::string name, nlohmann::json schema,
      std::function<void(Validator&, const std::string&)> check) {
    Member m{std::move(name), std::move(schema), false};
    m.decode = [check](Validator& v, const std::string& p, T&) {
      if (check) check(v, p);
    };
    m.encode = [](const T&) { return nlohmann::json(); };
    members_.push_back(std::move(m));
    return *this;
  }

  /// Decodes the object at `pointer` ("" for the root) into `out`, which
  /// holds the defaults of the members left out. An absent object is no
  /// error (the caller says whether the block is required).
  void DecodeInto(Validator& v, const std::string& pointer, T& out) const {
    const nlohmann::json* node = v.Object(pointer, false);
    if (!node) return;
    for (const auto& [key, unused] : node->items()) {
      bool is_known = false;
      for (const Member& m : members_) is_known = is_known || m.name == key;
      if (!is_known) {
        v.Error(pointer + "/" + key,
                "is not a known field here (known: " + Names() + ")");
      }
    }
    for (const Member& m : members_) {
      const std::string p = pointer + "/" + m.name;
      if (node->contains(m.name)) {
        m.decode(v, p, out);
      } else if (m.required) {
        v.Error(p, "is required");
      }
    }
  }

  /// The canonical JSON of `value`: every member, defaults included; an
  /// optional member that is not set is left out.
  nlohmann::json Encode(const T& value) const {
    nlohmann::json out = nlohmann::json::object();
    for (const Member& m : members_) {
      nlohmann::json j = m.encode(value);
      if (!j.is_null()) out[m.name] = std::move(j);
    }
    return out;
  }

  /// The JSON Schema of the block, each member's default being what a
  /// default-constructed T encodes (required members have none).
  nlohmann::json Schema() const {
    nlohmann::json properties = nlohmann::json::object();
    nlohmann::json required = nlohmann::json::array();
    const T defaults{};
    for (const Member& m : members_) {
      nlohmann::json s = m.schema;
      if (m.required) {
        required.push_back(m.name);
      } else if (!s.contains("default")) {
        nlohmann::json d = m.encode(defaults);
        if (!d.is_null()) s["default"] = std::move(d);
      }
      properties[m.name] = std::move(s);
    }
    nlohmann::json schema = {{"type", "object"},
                             {"description", description_},
                             {"properties", properties},
                             {"additionalProperties", false}};
    if (!required.empty()) schema["required"] = required;
    return schema;
  }

  /// The JSON Schema of a number member under `rule`.
  static nlohmann::json NumberSchema(const NumberRule& rule,
                                     const std::string& unit, std::string doc,
                                     double example) {
    nlohmann::json s = {{"type", rule.integer ? "integer" : "number"}};
    if (rule.min) s["minimum"] = *rule.min;
    if (rule.max) s["maximum"] = *rule.max;
    if (rule.exclusive_min) s["exclusiveMinimum"] = *rule.exclusive_min;
    if (!unit.empty()) {
      s["x-unit"] = unit;
      doc += " (" + unit + ")";
    }
    s["description"] = std::move(doc);
    s["examples"] = {example};
    return s;
  }

 private:
  std::string Names() const {
    std::string names;
    for (const Member& m : members_)
      names += (names.empty() ? "" : ", ") + m.name;
    return names;
  }

  std::string description_;
  std::vector<Member> members_;
};

}  // namespace utcell::api
