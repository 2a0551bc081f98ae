#include "engine/programs/val3_reader.h"

#include <charconv>
#include <cmath>
#include <memory>
#include <set>
#include <utility>

// The subset read, and why (docs/programs.md, "The VAL3 subset read"):
// - XML: elements, attributes in double or single quotes, the five
//   predefined entities and character references, comments, CDATA, an XML
//   declaration. No DOCTYPE (so no entity of one's own and no entity
//   expansion: the billion laughs cannot happen), no processing instruction
//   but the declaration, no text but whitespace outside <Code>.
// - A project <Project> with <Parameters>, <Programs> of <Program file>,
//   <Database> of <Data file> and an empty <Libraries>: a library would be
//   another application's code, not read here.
// - Data <Database><Datas> of <Data name type size [xsi:type="array"]>,
//   each with <Value key> for every element 0 … size − 1, of the types
//   pointRx, jointRx, tool, frame, mdesc, dio, num and bool.
// - Programs <Programs> of <Program name> with <Locals> (num and bool) and
//   <Code>, no <Parameters>. The code: begin/end, `//` comments, movej,
//   movel, waitEndMove, wait, dio and num assignments, for/while/if, call of
//   a program without parameters, cls/put/putln (ignored: they only print).
//   Expressions of numbers, true/false, num/bool variables and elements,
//   size(), + − * /, comparisons, and/or/!, parentheses.

namespace utcell::programs {

Val3Error::Val3Error(std::string file, int line, std::string construct,
                     const std::string& message)
    : InvalidArgument(file + ":" + std::to_string(line),
                      file + ":" + std::to_string(line) + ": " + message),
      file_(std::move(file)),
      line_(line),
      construct_(std::move(construct)) {}

std::string Val3ReadApplication::Where(const Val3Step& s) const {
  const std::string f = s.file < files.size() ? files[s.file] : "?";
  return f + ":" + std::to_string(s.line);
}

namespace {

// --- a strict XML tokenizer for the subset ----------------------------------

struct XmlAttr {
  std::string_view name;
  std::string value;
};

struct XmlEvent {
  enum Kind { kStart, kEnd, kCData, kEof } kind = kEof;
  std::string_view name;
  std::vector<XmlAttr> attrs;
  bool empty = false;     // <x/>: a kEnd follows
  std::string_view text;  // kCData
  int line = 1;
  const std::string* Attr(std::string_view n) const {
    for (const XmlAttr& a : attrs) {
      if (a.name == n) return &a.value;
    }
    return nullptr;
  }
};

class XmlReader {
 public:
  XmlReader(std::string_view text, const std::string& file)
      : s_(text), file_(file) {}

  [[noreturn]] void Fail(const std::string& construct,
                         const std::string& message) const {
    throw Val3Error(file_, line_, construct, message);
  }
  [[noreturn]] void FailAt(int line, const std::string& construct,
                           const std::string& message) const {
    throw Val3Error(file_, line, construct, message);
  }
  const std::string& file() const { return file_; }

  XmlEvent Next() {
    XmlEvent e;
    if (pending_end_) {
      pending_end_ = false;
      e.kind = XmlEvent::kEnd;
      e.name = stack_.back();
      e.line = line_;
      stack_.pop_back();
      return e;
    }
    for (;;) {
      while (pos_ < s_.size() && s_[pos_] != '<') {
        const char c = s_[pos_];
        if (c != ' ' && c != '\t' && c != '\r' && c != '\n') {
          Fail("text", "text outside an element's markup is not read");
        }
        Advance();
      }
      if (pos_ >= s_.size()) {
        if (!stack_.empty()) {
          Fail("<" + std::string(stack_.back()) + ">",
               "the file ends inside <" + std::string(stack_.back()) + ">");
        }
        if (!seen_root_) Fail("document", "no root element");
        e.kind = XmlEvent::kEof;
        e.line = line_;
        return e;
      }
      if (Starts("<?")) {
        if (seen_any_ || !Starts("<?xml ")) {
          Fail("processing instruction",
               "a processing instruction other than the leading XML "
               "declaration");
        }
        const std::size_t end = s_.find("?>", pos_);
        if (end == std::string_view::npos)
          Fail("XML declaration", "unterminated XML declaration");
        AdvanceTo(end + 2);
        seen_any_ = true;
        continue;
      }
      seen_any_ = true;
      if (Starts("<!--")) {
        const std::size_t end = s_.find("-->", pos_ + 4);
        if (end == std::string_view::npos)
          Fail("comment", "unterminated comment");
        AdvanceTo(end + 3);
        continue;
      }
      if (Starts("<![CDATA[")) {
        if (stack_.empty()) Fail("CDATA", "CDATA outside the root element");
        const std::size_t begin = pos_ + 9;
        const std::size_t end = s_.find("]]>", begin);
        if (end == std::string_view::npos) Fail("CDATA", "unterminated CDATA");
        e.kind = XmlEvent::kCData;
        e.line = line_;
        e.text = s_.substr(begin, end - begin);
        AdvanceTo(end + 3);
        return e;
      }
      if (Starts("<!")) {
        Fail("<!DOCTYPE>",
             "a DOCTYPE or other declaration is not read (no entities)");
      }
      if (Starts("</")) {
        AdvanceTo(pos_ + 2);
        const std::string_view name = Name("end tag");
        SkipSpace();
        if (pos_ >= s_.size() || s_[pos_] != '>')
          Fail("</" + std::string(name) + ">", "malformed end tag");
        Advance();
        if (stack_.empty() || stack_.back() != name) {
          Fail("</" + std::string(name) + ">",
               stack_.empty() ? "an end tag without its start"
                              : "</" + std::string(name) + "> closes <" +
                                    std::string(stack_.back()) + ">");
        }
        stack_.pop_back();
        e.kind = XmlEvent::kEnd;
        e.name = name;
        e.line = line_;
        return e;
      }
      // A start tag.
      Advance();
      e.kind = XmlEvent::kStart;
      e.line = line_;
      e.name = Name("element");
      if (stack_.empty()) {
        if (seen_root_) Fail("<" + std::string(e.name) + ">", "a second root");
        seen_root_ = true;
      }
      if (stack_.size() >= 32) Fail("element", "elements nested too deep");
      for (;;) {
        const bool space = SkipSpace();
        if (pos_ >= s_.size()) Fail("element", "the file ends inside a tag");
        if (s_[pos_] == '>') {
          Advance();
          break;
        }
        if (Starts("/>")) {
          AdvanceTo(pos_ + 2);
          e.empty = true;
          break;
        }
        if (!space) Fail("attribute", "attributes must be separated by space");
        XmlAttr a;
        a.name = Name("attribute");
        SkipSpace();
        if (pos_ >= s_.size() || s_[pos_] != '=')
          Fail(std::string(a.name), "attribute without '='");
        Advance();
        SkipSpace();
        if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\''))
          Fail(std::string(a.name), "attribute value not quoted");
        const char q = s_[pos_];
        Advance();
        const std::size_t end = s_.find(q, pos_);
        if (end == std::string_view::npos)
          Fail(std::string(a.name), "unterminated attribute value");
        a.value = Unescape(s_.substr(pos_, end - pos_), a.name);
        AdvanceTo(end + 1);
        for (const XmlAttr& b : e.attrs) {
          if (b.name == a.name)
            Fail(std::string(a.name), "attribute given twice");
        }
        if (e.attrs.size() >= 64) Fail("element", "too many attributes");
        e.attrs.push_back(std::move(a));
      }
      stack_.push_back(e.name);
      if (e.empty) pending_end_ = true;
      return e;
    }
  }

  int line() const { return line_; }

 private:
  bool Starts(std::string_view p) const {
    return s_.substr(pos_).starts_with(p);
  }
  void Advance() {
    if (s_[pos_] == '\n') ++line_;
    ++pos_;
  }
  void AdvanceTo(std::size_t p) {
    while (pos_ < p) Advance();
  }
  bool SkipSpace() {
    bool any = false;
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' ||
                                s_[pos_] == '\r' || s_[pos_] == '\n')) {
      Advance();
      any = true;
    }
    return any;
  }
  static bool NameChar(char c, bool first) {
    const bool alpha =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    if (first) return alpha;
    return alpha || (c >= '0' && c <= '9') || c == '-' || c == '.' || c == ':';
  }
  std::string_view Name(const std::string& what) {
    const std::size_t b = pos_;
    if (pos_ >= s_.size() || !NameChar(s_[pos_], true))
      Fail(what, "malformed " + what + " name");
    while (pos_ < s_.size() && NameChar(s_[pos_], false)) ++pos_;
    return s_.substr(b, pos_ - b);
  }
  std::string Unescape(std::string_view v, std::string_view attr) {
    std::string out;
    out.reserve(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      const char c = v[i];
      if (c == '<') Fail(std::string(attr), "'<' in an attribute value");
      if (c == '\n') ++line_;
      if (c != '&') {
        out += c;
        continue;
      }
      const std::size_t semi = v.find(';', i);
      if (semi == std::string_view::npos || semi - i > 10)
        Fail(std::string(attr), "malformed entity reference");
      const std::string_view ent = v.substr(i + 1, semi - i - 1);
      if (ent == "lt") {
        out += '<';
      } else if (ent == "gt") {
        out += '>';
      } else if (ent == "amp") {
        out += '&';
      } else if (ent == "quot") {
        out += '"';
      } else if (ent == "apos") {
        out += '\'';
      } else if (ent.size() >= 2 && ent[0] == '#') {
        const bool hex = ent[1] == 'x';
        unsigned long cp = 0;
        const std::string_view digits = ent.substr(hex ? 2 : 1);
        const auto r = std::from_chars(
            digits.data(), digits.data() + digits.size(), cp, hex ? 16 : 10);
        if (digits.empty() || r.ec != std::errc() ||
            r.ptr != digits.data() + digits.size() || cp == 0 || cp > 0x7f) {
          Fail(std::string(attr),
               "character reference outside ASCII or malformed");
        }
        out += static_cast<char>(cp);
      } else {
        Fail("&" + std::string(ent) + ";", "unknown entity");
      }
      i = semi;
    }
    return out;
  }

  std::string_view s_;
  std::string file_;
  std::size_t pos_ = 0;
  int line_ = 1;
  bool seen_root_ = false, seen_any_ = false, pending_end_ = false;
  std::vector<std::string_view> stack_;
};

// Skips the rest of an element whose start was just read (not empty).
void ExpectEnd(XmlReader& x, const XmlEvent& start) {
  if (start.empty) {
    x.Next();
    return;
  }
  const XmlEvent e = x.Next();
  if (e.kind != XmlEvent::kEnd) {
    x.FailAt(
        e.line,
        e.kind == XmlEvent::kStart ? "<" + std::string(e.name) + ">" : "CDATA",
        "<" + std::string(start.name) + "> holds nothing here");
  }
}

void ExpectRoot(XmlReader& x, XmlEvent& e, std::string_view name,
                std::string_view ns) {
  e = x.Next();
  if (e.kind != XmlEvent::kStart || e.name != name) {
    x.FailAt(e.line, "<" + std::string(e.name) + ">",
             "the root element must be <" + std::string(name) + ">");
  }
  const std::string* xmlns = e.Attr("xmlns");
  if (xmlns && !xmlns->starts_with(ns)) {
    x.FailAt(e.line, "xmlns",
             "namespace " + *xmlns + " is not " + std::string(ns) + "…");
  }
}

void ExpectEof(XmlReader& x) {
  const XmlEvent e = x.Next();
  if (e.kind != XmlEvent::kEof) x.FailAt(e.line, "document", "after the root");
}

const std::string& Required(const XmlReader& x, const XmlEvent& e,
                            std::string_view attr) {
  const std::string* v = e.Attr(attr);
  if (!v) {
    x.FailAt(e.line, std::string(attr),
             "<" + std::string(e.name) + "> without " + std::string(attr));
  }
  return *v;
}

double Number(const XmlReader& x, const XmlEvent& e, std::string_view attr) {
  const std::string& v = Required(x, e, attr);
  double d = 0;
  const char* b = v.data();
  const char* end = v.data() + v.size();
  if (b != end && *b == '+') ++b;
  const auto r = std::from_chars(b, end, d);
  if (v.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(d)) {
    x.FailAt(e.line, std::string(attr),
             std::string(attr) + "=\"" + v.substr(0, 40) +
                 "\" is not a finite number");
  }
  return d;
}

std::size_t Count(const XmlReader& x, const XmlEvent& e, std::string_view attr,
                  std::size_t max) {
  const std::string& v = Required(x, e, attr);
  std::size_t n = 0;
  const auto r = std::from_chars(v.data(), v.data() + v.size(), n);
  if (v.empty() || r.ec != std::errc() || r.ptr != v.data() + v.size()) {
    x.FailAt(e.line, std::string(attr),
             std::string(attr) + "=\"" + v.substr(0, 40) +
                 "\" is not a non-negative integer");
  }
  if (n > max) {
    x.FailAt(
        e.line, std::string(attr),
        std::string(attr) + "=" + v + " is more than " + std::to_string(max));
  }
  return n;
}

bool IsIdent(std::string_view s) {
  if (s.empty() || s.size() > 64) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    const bool alpha =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
    if (!alpha && !(i > 0 && c >= '0' && c <= '9')) return false;
  }
  return true;
}

Val3Pose PoseOf(const XmlReader& x, const XmlEvent& e) {
  return {Number(x, e, "x"),  Number(x, e, "y"),  Number(x, e, "z"),
          Number(x, e, "rx"), Number(x, e, "ry"), Number(x, e, "rz")};
}

bool Choice(const XmlReader& x, const XmlEvent& e, std::string_view attr,
            std::string_view no, std::string_view yes) {
  const std::string& v = Required(x, e, attr);
  if (v == no) return false;
  if (v == yes) return true;
  x.FailAt(e.line, std::string(attr),
           std::string(attr) + "=\"" + v.substr(0, 40) + "\" is neither " +
               std::string(no) + " nor " + std::string(yes));
}

// Attributes a value of `type` may have beyond `key` (the rest are refused:
// a VAL3 value the subset does not model, e.g. a 4-axis pointRx's `forearm`,
// would be dropped silently otherwise).
const std::set<std::string_view>& AllowedAttrs(std::string_view type) {
  static const std::map<std::string_view, std::set<std::string_view>> k = {
      {"pointRx",
       {"key", "x", "y", "z", "rx", "ry", "rz", "shoulder", "elbow", "wrist",
        "fatherId"}},
      {"jointRx", {"key", "j1", "j2", "j3", "j4", "j5", "j6"}},
      {"tool",
       {"key", "x", "y", "z", "rx", "ry", "rz", "fatherId", "ioLink", "otime",
        "ctime"}},
      {"frame", {"key", "x", "y", "z", "rx", "ry", "rz", "fatherId"}},
      {"mdesc",
       {"key", "accel", "vel", "decel", "tvel", "rvel", "blend", "leave",
        "reach"}},
      {"dio", {"key", "link"}},
      {"num", {"key", "value"}},
      {"bool", {"key", "value"}},
  };
  static const std::set<std::string_view> none;
  const auto it = k.find(type);
  return it == k.end() ? none : it->second;
}

std::string Father(const XmlReader& x, const XmlEvent& e,
                   std::string_view fallback) {
  const std::string* f = e.Attr("fatherId");
  if (!f) return std::string(fallback);
  // name[index]
  const std::size_t open = f->find('[');
  if (open == std::string::npos || f->back() != ']' ||
      !IsIdent(std::string_view(*f).substr(0, open))) {
    x.FailAt(e.line, "fatherId",
             "fatherId=\"" + f->substr(0, 40) + "\" is not name[index]");
  }
  return *f;
}

}  // namespace

Val3Data ReadVal3Data(std::string_view text, const std::string& file,
                      const Val3Limits& limits) {
  XmlReader x(text, file);
  XmlEvent e;
  ExpectRoot(x, e, "Database", "http://www.staubli.com/robotics/VAL3/Data/");
  Val3Data data;
  std::set<std::string> names;
  std::size_t values = 0;
  bool datas = false;
  for (;;) {
    e = x.Next();
    if (e.kind == XmlEvent::kEnd) break;
    if (e.kind != XmlEvent::kStart || e.name != "Datas" || datas) {
      x.FailAt(e.line, "<" + std::string(e.name) + ">",
               "a data file holds one <Datas> only");
    }
    datas = true;
    if (e.empty) {
      x.Next();
      continue;
    }
    for (;;) {
      XmlEvent d = x.Next();
      if (d.kind == XmlEvent::kEnd) break;
      if (d.kind != XmlEvent::kStart || d.name != "Data") {
        x.FailAt(d.line, "<" + std::string(d.name) + ">",
                 "<Datas> holds <Data> elements only");
      }
      const std::string name = Required(x, d, "name");
      if (!IsIdent(name)) x.FailAt(d.line, "name", "bad data name " + name);
      if (!names.insert(name).second)
        x.FailAt(d.line, name, "data " + name + " declared twice");
      const std::string type = Required(x, d, "type");
      const std::string* xt = d.Attr("xsi:type");
      if (xt && *xt != "array" && *xt != "element") {
        x.FailAt(d.line, "xsi:type", "data of xsi:type " + *xt);
      }
      const std::set<std::string_view>& allowed = AllowedAttrs(type);
      if (allowed.empty()) {
        x.FailAt(d.line, "type " + type,
                 "data " + name + " of type " + type.substr(0, 40) +
                     " is outside the subset read (pointRx, jointRx, tool, "
                     "frame, mdesc, dio, num, bool)");
      }
      for (const XmlAttr& a : d.attrs) {
        if (a.name != "name" && a.name != "access" && a.name != "xsi:type" &&
            a.name != "type" && a.name != "size" && a.name != "xmlns") {
          x.FailAt(d.line, std::string(a.name),
                   "attribute " + std::string(a.name) + " of <Data>");
        }
      }
      const std::size_t size =
          d.Attr("size") ? Count(x, d, "size", limits.max_array_size) : 1;
      values += size;
      if (values > limits.max_values) {
        x.FailAt(d.line, "size",
                 "the data hold more than " +
                     std::to_string(limits.max_values) + " values");
      }
      // The values, into the array of its type (sized when the key runs
      // over the values, not from `size` up front: a hostile size never
      // allocates more than the values written).
      std::vector<char> seen;
      std::size_t got = 0;
      Val3PointArray* pa = nullptr;
      std::vector<std::array<double, 6>>* ja = nullptr;
      std::vector<Val3Frame>* fa = nullptr;
      std::vector<Val3Mdesc>* ma = nullptr;
      std::vector<Val3Dio>* da = nullptr;
      std::vector<double>* na = nullptr;
      if (type == "pointRx") pa = &data.points[name];
      if (type == "jointRx") ja = &data.joints[name];
      if (type == "tool") fa = &data.tools[name];
      if (type == "frame") fa = &data.frames[name];
      if (type == "mdesc") ma = &data.mdescs[name];
      if (type == "dio") da = &data.dios[name];
      if (type == "num") na = &data.nums[name];
      if (type == "bool") na = &data.bools[name];
      bool first_point = true;
      if (!d.empty) {
        for (;;) {
          XmlEvent v = x.Next();
          if (v.kind == XmlEvent::kEnd) break;
          if (v.kind != XmlEvent::kStart || v.name != "Value") {
            x.FailAt(v.line, "<" + std::string(v.name) + ">",
                     "<Data> holds <Value> elements only");
          }
          for (const XmlAttr& a : v.attrs) {
            if (!allowed.contains(a.name)) {
              x.FailAt(v.line, std::string(a.name),
                       "attribute " + std::string(a.name) + " of a " + type +
                           " value is outside the subset read");
            }
          }
          const std::size_t key = Count(x, v, "key", size);
          if (key >= size) {
            x.FailAt(v.line, "key",
                     "key " + std::to_string(key) + " is outside " + name +
                         "'s size " + std::to_string(size));
          }
          if (seen.size() <= key) seen.resize(key + 1, 0);
          if (seen[key]) {
            x.FailAt(v.line, "key",
                     "key " + std::to_string(key) + " of " + name + " twice");
          }
          seen[key] = 1;
          ++got;
          auto put = [&](auto& vec, auto value) {
            if (vec.size() <= key) vec.resize(key + 1);
            vec[key] = std::move(value);
          };
          if (pa) {
            Val3PointRx p;
            p.pose = PoseOf(x, v);
            p.config.righty = Choice(x, v, "shoulder", "lefty", "righty");
            p.config.enegative =
                Choice(x, v, "elbow", "epositive", "enegative");
            p.config.wnegative =
                Choice(x, v, "wrist", "wpositive", "wnegative");
            const std::string father = Father(x, v, "world[0]");
            if (first_point) {
              pa->father = father;
              first_point = false;
            } else if (father != pa->father) {
              x.FailAt(v.line, "fatherId",
                       name + "'s points name different fathers (" +
                           pa->father + ", " + father + ")");
            }
            put(pa->points, p);
          } else if (ja) {
            put(*ja,
                std::array<double, 6>{Number(x, v, "j1"), Number(x, v, "j2"),
                                      Number(x, v, "j3"), Number(x, v, "j4"),
                                      Number(x, v, "j5"), Number(x, v, "j6")});
          } else if (fa) {
            put(*fa,
                Val3Frame{
                    PoseOf(x, v),
                    Father(x, v, type == "tool" ? "flange[0]" : "world[0]")});
          } else if (ma) {
            Val3Mdesc m;
            m.accel_pct = Number(x, v, "accel");
            m.vel_pct = Number(x, v, "vel");
            m.decel_pct = Number(x, v, "decel");
            m.tvel_mm_per_s = Number(x, v, "tvel");
            m.rvel_deg_per_s = Number(x, v, "rvel");
            m.blend = Required(x, v, "blend");
            if (m.blend != "off" && m.blend != "joint" &&
                m.blend != "Cartesian") {
              x.FailAt(v.line, "blend",
                       "blend=\"" + m.blend.substr(0, 40) +
                           "\" is not off, joint or Cartesian");
            }
            m.leave_mm = Number(x, v, "leave");
            m.reach_mm = Number(x, v, "reach");
            if (m.tvel_mm_per_s <= 0 || m.rvel_deg_per_s <= 0 ||
                m.accel_pct <= 0 || m.vel_pct <= 0 || m.decel_pct <= 0 ||
                m.leave_mm < 0 || m.reach_mm < 0) {
              x.FailAt(v.line, "mdesc",
                       name +
                           ": speeds and accelerations must be positive, "
                           "leave and reach not negative");
            }
            put(*ma, m);
          } else if (da) {
            const std::string& link = Required(x, v, "link");
            Val3Dio io{link, link.find("%I") != std::string::npos};
            if (!io.input && link.find("%Q") == std::string::npos) {
              x.FailAt(v.line, "link",
                       "link=\"" + link.substr(0, 40) +
                           "\" names neither an input (%I) nor an output "
                           "(%Q)");
            }
            put(*da, io);
          } else if (type == "num") {
            put(*na, Number(x, v, "value"));
          } else {
            put(*na, Choice(x, v, "value", "false", "true") ? 1.0 : 0.0);
          }
          ExpectEnd(x, v);
        }
      }
      if (got != size) {
        x.FailAt(d.line, name,
                 name + " declares " + std::to_string(size) +
                     " elements and gives " + std::to_string(got));
      }
    }
  }
  ExpectEof(x);
  return data;
}

namespace {

// --- the code of a program --------------------------------------------------

struct Token {
  enum Kind { kIdent, kNumber, kString, kOp, kEnd } kind = kEnd;
  std::string_view text;
  double number = 0;
};

// What a name refers to.
enum class RefKind {
  kLocal,
  kNum,
  kBool,
  kPoint,
  kJoint,
  kTool,
  kFrame,
  kMdesc,
  kDio,
};

struct Expr {
  enum Op {
    kNumber,
    kRef,  // name, children[0] the index when given
    kSize,
    kNeg,
    kNot,
    kAdd,
    kSub,
    kMul,
    kDiv,
    kEq,
    kNe,
    kLt,
    kLe,
    kGt,
    kGe,
    kAnd,
    kOr,
  } op = kNumber;
  double number = 0;
  std::string name;
  RefKind ref = RefKind::kLocal;
  std::vector<Expr> children;
};

struct Stmt {
  enum Kind {
    kNoop,
    kMove,
    kWaitEndMove,
    kAssign,
    kWait,
    kFor,
    kWhile,
    kIf,
    kCall,
  } kind = kNoop;
  int line = 0;
  bool linear = false;     // kMove: movel
  std::vector<Expr> args;  // kMove: point, tool, mdesc; kAssign: target,
                           // value; kWait/kWhile/kIf: the condition;
                           // kFor: var, from, to, step
  std::vector<Stmt> body, orelse;
  std::string callee;
};

struct Program {
  std::string name;
  std::string file;  // with the prefix
  std::uint16_t file_index = 0;
  std::map<std::string, std::size_t> locals;  // name → size
  std::vector<Stmt> code;
};

struct Scope {
  const Val3Data* data;
  const std::map<std::string, std::size_t>* locals;
  const std::set<std::string>* programs;
};

class CodeParser {
 public:
  CodeParser(const std::string& file, const Scope& scope)
      : file_(file), scope_(scope) {}

  std::vector<Stmt> Parse(std::string_view code, int first_line) {
    // Lines, with their numbers in the file.
    std::vector<std::pair<int, std::string_view>> lines;
    int line = first_line;
    std::size_t b = 0;
    for (std::size_t i = 0; i <= code.size(); ++i) {
      if (i == code.size() || code[i] == '\n') {
        std::string_view l = code.substr(b, i - b);
        // A `//` inside a string literal: putln("a // b") keeps its text;
        // only the statement's tokens matter here, and strings are checked
        // by the tokenizer, so cut at the first // outside quotes.
        std::size_t cut = std::string_view::npos;
        bool in_string = false;
        for (std::size_t k = 0; k < l.size(); ++k) {
          if (l[k] == '"') in_string = !in_string;
          if (!in_string && k + 1 < l.size() && l[k] == '/' &&
              l[k + 1] == '/') {
            cut = k;
            break;
          }
        }
        if (cut != std::string_view::npos) l = l.substr(0, cut);
        lines.emplace_back(line, l);
        b = i + 1;
        ++line;
      }
    }
    lines_ = &lines;
    next_ = 0;
    // begin … end
    SkipBlank();
    if (next_ >= lines.size() ||
        Words(next_) != std::vector<std::string>{"begin"})
      Fail(next_ < lines.size() ? lines[next_].first : first_line, "begin",
           "the code must start with begin");
    ++next_;
    std::vector<Stmt> body = Block({"end"});
    ++next_;
    SkipBlank();
    if (next_ < lines.size())
      Fail(lines[next_].first, "after end", "code after end");
    return body;
  }

 private:
  [[noreturn]] void Fail(int line, const std::string& construct,
                         const std::string& message) const {
    throw Val3Error(file_, line, construct, message);
  }

  void SkipBlank() {
    while (next_ < lines_->size() && Blank((*lines_)[next_].second)) ++next_;
  }
  static bool Blank(std::string_view l) {
    for (char c : l) {
      if (c != ' ' && c != '\t' && c != '\r') return false;
    }
    return true;
  }
  // The first word of a line (for the block ends).
  std::vector<std::string> Words(std::size_t i) const {
    std::vector<std::string> w;
    std::string cur;
    for (char c : (*lines_)[i].second) {
      if (c == ' ' || c == '\t' || c == '\r') {
        if (!cur.empty()) w.push_back(std::move(cur));
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (!cur.empty()) w.push_back(std::move(cur));
    return w;
  }

  std::vector<Stmt> Block(const std::set<std::string>& ends) {
    std::vector<Stmt> out;
    for (;;) {
      SkipBlank();
      if (next_ >= lines_->size()) {
        Fail(lines_->empty() ? 0 : lines_->back().first, *ends.begin(),
             "the code ends before " + *ends.begin());
      }
      const std::vector<std::string> w = Words(next_);
      if (w.size() == 1 && ends.contains(w[0])) return out;
      out.push_back(Statement());
    }
  }

  // --- tokens of the current line ---
  void Tokenize(int line, std::string_view l) {
    tokens_.clear();
    tok_ = 0;
    std::size_t i = 0;
    while (i < l.size()) {
      const char c = l[i];
      if (c == ' ' || c == '\t' || c == '\r') {
        ++i;
        continue;
      }
      Token t;
      const std::size_t b = i;
      if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_') {
        while (i < l.size() &&
               ((l[i] >= 'a' && l[i] <= 'z') || (l[i] >= 'A' && l[i] <= 'Z') ||
                (l[i] >= '0' && l[i] <= '9') || l[i] == '_'))
          ++i;
        t.kind = Token::kIdent;
      } else if ((c >= '0' && c <= '9') || c == '.') {
        const auto r =
            std::from_chars(l.data() + i, l.data() + l.size(), t.number);
        if (r.ec != std::errc() || !std::isfinite(t.number))
          Fail(line, "number", "malformed number");
        i = static_cast<std::size_t>(r.ptr - l.data());
        t.kind = Token::kNumber;
      } else if (c == '"') {
        const std::size_t end = l.find('"', i + 1);
        if (end == std::string_view::npos)
          Fail(line, "string", "unterminated string");
        i = end + 1;
        t.kind = Token::kString;
      } else {
        static const char* const kOps[] = {"==", "!=", "<=", ">=", "<", ">",
                                           "=",  "+",  "-",  "*",  "/", "(",
                                           ")",  "[",  "]",  ",",  "!"};
        bool found = false;
        for (const char* op : kOps) {
          if (l.substr(i).starts_with(op)) {
            i += std::string_view(op).size();
            found = true;
            break;
          }
        }
        if (!found) {
          Fail(line, std::string("'") + c + "'",
               std::string("character '") + c + "' is outside the subset read");
        }
        t.kind = Token::kOp;
      }
      t.text = l.substr(b, i - b);
      tokens_.push_back(t);
      if (tokens_.size() > 256) Fail(line, "statement", "statement too long");
    }
    tokens_.push_back(Token{});
    line_ = line;
  }
  const Token& Peek() const { return tokens_[tok_]; }
  Token Take() {
    const Token t = tokens_[tok_];
    if (t.kind != Token::kEnd) ++tok_;
    return t;
  }
  bool Is(std::string_view text) const {
    return Peek().kind != Token::kEnd && Peek().kind != Token::kString &&
           Peek().text == text;
  }
  void Expect(std::string_view text) {
    if (!Is(text)) {
      Fail(line_,
           std::string(Peek().text.empty() ? "end of line" : Peek().text),
           "expected '" + std::string(text) + "'" +
               (Peek().text.empty()
                    ? " before the end of the line"
                    : ", found '" + std::string(Peek().text) + "'"));
    }
    Take();
  }
  void ExpectEndOfLine() {
    if (Peek().kind != Token::kEnd) {
      Fail(line_, std::string(Peek().text),
           "unexpected '" + std::string(Peek().text) + "' at the line's end");
    }
  }
  std::string Ident(const std::string& what) {
    if (Peek().kind != Token::kIdent) {
      Fail(line_, std::string(Peek().text),
           "expected " + what + ", found '" + std::string(Peek().text) + "'");
    }
    return std::string(Take().text);
  }

  std::optional<RefKind> Resolve(const std::string& name) const {
    if (scope_.locals->contains(name)) return RefKind::kLocal;
    const Val3Data& d = *scope_.data;
    if (d.nums.contains(name)) return RefKind::kNum;
    if (d.bools.contains(name)) return RefKind::kBool;
    if (d.points.contains(name)) return RefKind::kPoint;
    if (d.joints.contains(name)) return RefKind::kJoint;
    if (d.tools.contains(name)) return RefKind::kTool;
    if (d.frames.contains(name)) return RefKind::kFrame;
    if (d.mdescs.contains(name)) return RefKind::kMdesc;
    if (d.dios.contains(name)) return RefKind::kDio;
    return std::nullopt;
  }

  // A reference name or name[index].
  Expr Ref() {
    Expr e;
    e.op = Expr::kRef;
    e.name = Ident("a name");
    const std::optional<RefKind> k = Resolve(e.name);
    if (!k) Fail(line_, e.name, "unknown name '" + e.name + "'");
    e.ref = *k;
    if (Is("[")) {
      Take();
      e.children.push_back(Expression());
      Expect("]");
    }
    return e;
  }

  Expr Expression() { return Or(); }
  Expr Binary(Expr::Op op, Expr a, Expr b) {
    Expr e;
    e.op = op;
    e.children.push_back(std::move(a));
    e.children.push_back(std::move(b));
    return e;
  }
  Expr Or() {
    Expr a = And();
    while (Is("or")) {
      Take();
      a = Binary(Expr::kOr, std::move(a), And());
    }
    return a;
  }
  Expr And() {
    Expr a = Compare();
    while (Is("and")) {
      Take();
      a = Binary(Expr::kAnd, std::move(a), Compare());
    }
    return a;
  }
  Expr Compare() {
    Expr a = Sum();
    static const std::pair<const char*, Expr::Op> kOps[] = {
        {"==", Expr::kEq}, {"!=", Expr::kNe}, {"<=", Expr::kLe},
        {">=", Expr::kGe}, {"<", Expr::kLt},  {">", Expr::kGt}};
    for (const auto& [text, op] : kOps) {
      if (Is(text)) {
        Take();
        return Binary(op, std::move(a), Sum());
      }
    }
    return a;
  }
  Expr Sum() {
    Expr a = Product();
    while (Is("+") || Is("-")) {
      const Expr::Op op = Take().text == "+" ? Expr::kAdd : Expr::kSub;
      a = Binary(op, std::move(a), Product());
    }
    return a;
  }
  Expr Product() {
    Expr a = Unary();
    while (Is("*") || Is("/")) {
      const Expr::Op op = Take().text == "*" ? Expr::kMul : Expr::kDiv;
      a = Binary(op, std::move(a), Unary());
    }
    return a;
  }
  Expr Unary() {
    if (++depth_ > 64) Fail(line_, "expression", "expression nested too deep");
    Expr r;
    if (Is("-") || Is("!")) {
      r.op = Take().text == "-" ? Expr::kNeg : Expr::kNot;
      r.children.push_back(Unary());
    } else {
      r = Primary();
    }
    --depth_;
    return r;
  }
  Expr Primary() {
    const Token& t = Peek();
    Expr e;
    if (t.kind == Token::kNumber) {
      e.number = Take().number;
      return e;
    }
    if (Is("(")) {
      Take();
      e = Expression();
      Expect(")");
      return e;
    }
    if (Is("true") || Is("false")) {
      e.number = Take().text == "true" ? 1 : 0;
      return e;
    }
    if (Is("size")) {
      Take();
      Expect("(");
      e.op = Expr::kSize;
      e.children.push_back(Ref());
      if (!e.children[0].children.empty())
        Fail(line_, "size", "size() of an element");
      Expect(")");
      return e;
    }
    if (t.kind == Token::kIdent) {
      if (tokens_[tok_ + 1].kind == Token::kOp &&
          tokens_[tok_ + 1].text == "(") {
        Fail(line_, std::string(t.text) + "()",
             "function " + std::string(t.text) +
                 "() is outside the subset read (size() only)");
      }
      e = Ref();
      if (e.ref != RefKind::kLocal && e.ref != RefKind::kNum &&
          e.ref != RefKind::kBool && e.ref != RefKind::kDio) {
        Fail(line_, e.name,
             e.name + " is not a number, a bool or a dio in an expression");
      }
      return e;
    }
    Fail(line_, std::string(t.text.empty() ? "end of line" : t.text),
         "expected an expression, found '" + std::string(t.text) + "'");
  }

  Stmt Statement() {
    const auto& [line, text] = (*lines_)[next_];
    Tokenize(line, text);
    ++next_;
    Stmt s;
    s.line = line;
    const Token first = Peek();
    if (first.kind != Token::kIdent) {
      Fail(line, std::string(first.text),
           "a statement cannot start with '" + std::string(first.text) + "'");
    }
    const std::string_view w = first.text;
    if (w == "movel" || w == "movej") {
      Take();
      s.kind = Stmt::kMove;
      s.linear = w == "movel";
      Expect("(");
      s.args.push_back(Ref());
      Expect(",");
      s.args.push_back(Ref());
      Expect(",");
      s.args.push_back(Ref());
      Expect(")");
      const RefKind p = s.args[0].ref;
      if (p != RefKind::kPoint && !(p == RefKind::kJoint && !s.linear)) {
        Fail(line, s.args[0].name,
             std::string(w) + "'s target " + s.args[0].name + " is not a " +
                 (s.linear ? "pointRx" : "pointRx or jointRx"));
      }
      if (s.args[1].ref != RefKind::kTool)
        Fail(line, s.args[1].name, s.args[1].name + " is not a tool");
      if (s.args[2].ref != RefKind::kMdesc)
        Fail(line, s.args[2].name, s.args[2].name + " is not an mdesc");
    } else if (w == "waitEndMove") {
      Take();
      Expect("(");
      Expect(")");
      s.kind = Stmt::kWaitEndMove;
    } else if (w == "wait") {
      Take();
      Expect("(");
      s.kind = Stmt::kWait;
      s.args.push_back(Expression());
      Expect(")");
    } else if (w == "cls" || w == "putln" || w == "put") {
      // Printing on the pendant: ignored (a string or an expression).
      Take();
      Expect("(");
      if (w != "cls") {
        if (Peek().kind == Token::kString) {
          Take();
        } else {
          Expression();
        }
      }
      Expect(")");
    } else if (w == "call") {
      Take();
      s.kind = Stmt::kCall;
      s.callee = Ident("a program name");
      if (!scope_.programs->contains(s.callee)) {
        Fail(line, s.callee,
             "call of " + s.callee +
                 ", which is not a program of the "
                 "project");
      }
      Expect("(");
      Expect(")");
    } else if (w == "for") {
      Take();
      s.kind = Stmt::kFor;
      Expr var = Ref();
      if (var.ref != RefKind::kLocal && var.ref != RefKind::kNum)
        Fail(line, var.name, "the loop variable must be a num");
      s.args.push_back(std::move(var));
      Expect("=");
      s.args.push_back(Expression());
      Expect("to");
      s.args.push_back(Expression());
      if (Is("step")) {
        Take();
        s.args.push_back(Expression());
      } else {
        Expr one;
        one.number = 1;
        s.args.push_back(one);
      }
      ExpectEndOfLine();
      s.body = Block({"endFor"});
      ++next_;
      return s;
    } else if (w == "while") {
      Take();
      s.kind = Stmt::kWhile;
      s.args.push_back(Expression());
      ExpectEndOfLine();
      s.body = Block({"endWhile"});
      ++next_;
      return s;
    } else if (w == "if") {
      Take();
      s.kind = Stmt::kIf;
      s.args.push_back(Expression());
      ExpectEndOfLine();
      s.body = Block({"else", "endIf"});
      if (Words(next_)[0] == "else") {
        ++next_;
        s.orelse = Block({"endIf"});
      }
      ++next_;
      return s;
    } else if (tokens_[1].kind == Token::kOp &&
               (tokens_[1].text == "=" || tokens_[1].text == "[")) {
      s.kind = Stmt::kAssign;
      Expr target = Ref();
      if (target.ref != RefKind::kLocal && target.ref != RefKind::kNum &&
          target.ref != RefKind::kBool && target.ref != RefKind::kDio) {
        Fail(line, target.name,
             "assignment to " + target.name +
                 ", which is not a num, a bool or a dio");
      }
      s.args.push_back(std::move(target));
      Expect("=");
      s.args.push_back(Expression());
    } else {
      const bool known = w == "begin" || w == "end" || w == "endFor" ||
                         w == "endWhile" || w == "endIf" || w == "else";
      Fail(line, std::string(w),
           known ? std::string(w) + " without its block"
                 : "statement '" + std::string(w) +
                       "' is outside the subset read");
    }
    ExpectEndOfLine();
    return s;
  }

  std::string file_;
  Scope scope_;
  const std::vector<std::pair<int, std::string_view>>* lines_ = nullptr;
  std::size_t next_ = 0;
  std::vector<Token> tokens_;
  std::size_t tok_ = 0;
  int line_ = 0;
  int depth_ = 0;
};

Program ReadProgram(std::string_view text, const std::string& file,
                    const Val3Data& data, const std::set<std::string>& names) {
  XmlReader x(text, file);
  XmlEvent e;
  ExpectRoot(x, e, "Programs", "http://www.staubli.com/robotics/VAL3/Program/");
  Program p;
  p.file = file;
  XmlEvent prog = x.Next();
  if (prog.kind != XmlEvent::kStart || prog.name != "Program") {
    x.FailAt(prog.line, "<" + std::string(prog.name) + ">",
             "a program file holds one <Program>");
  }
  p.name = Required(x, prog, "name");
  if (!IsIdent(p.name)) x.FailAt(prog.line, "name", "bad program name");
  bool code = false;
  std::string_view code_text;
  int code_line = 0;
  if (!prog.empty) {
    for (;;) {
      XmlEvent c = x.Next();
      if (c.kind == XmlEvent::kEnd) break;
      if (c.kind != XmlEvent::kStart) x.FailAt(c.line, "CDATA", "stray CDATA");
      if (c.name == "Locals") {
        if (c.empty) {
          x.Next();
          continue;
        }
        for (;;) {
          XmlEvent l = x.Next();
          if (l.kind == XmlEvent::kEnd) break;
          if (l.kind != XmlEvent::kStart || l.name != "Local") {
            x.FailAt(l.line, "<" + std::string(l.name) + ">",
                     "<Locals> holds <Local> elements only");
          }
          const std::string name = Required(x, l, "name");
          const std::string type = Required(x, l, "type");
          if (!IsIdent(name)) x.FailAt(l.line, "name", "bad local name");
          if (type != "num" && type != "bool") {
            x.FailAt(l.line, "local of type " + type,
                     "local " + name + " of type " + type.substr(0, 40) +
                         " is outside the subset read (num, bool)");
          }
          const std::size_t size =
              l.Attr("size") ? Count(x, l, "size", 1 << 16) : 1;
          if (size == 0) x.FailAt(l.line, "size", "a local of size 0");
          if (!p.locals.emplace(name, size).second)
            x.FailAt(l.line, name, "local " + name + " declared twice");
          ExpectEnd(x, l);
        }
      } else if (c.name == "Code") {
        if (code) x.FailAt(c.line, "<Code>", "a second <Code>");
        code = true;
        if (!c.empty) {
          XmlEvent t = x.Next();
          if (t.kind == XmlEvent::kCData) {
            code_text = t.text;
            code_line = t.line;
            t = x.Next();
          }
          if (t.kind != XmlEvent::kEnd)
            x.FailAt(t.line, "<Code>", "<Code> holds one CDATA section");
        } else {
          x.Next();
        }
      } else {
        x.FailAt(c.line, "<" + std::string(c.name) + ">",
                 "element <" + std::string(c.name) +
                     "> of a program is outside the subset read (Locals, "
                     "Code; no Parameters)");
      }
    }
  }
  const XmlEvent after = x.Next();
  if (after.kind != XmlEvent::kEnd) {
    x.FailAt(after.line, "<Program>", "a program file holds one <Program>");
  }
  ExpectEof(x);
  if (!code)
    x.FailAt(prog.line, "<Code>", "program " + p.name + " has no code");
  const Scope scope{&data, &p.locals, &names};
  CodeParser parser(file, scope);
  p.code = parser.Parse(code_text, code_line);
  return p;
}

// --- running `start` --------------------------------------------------------

class Runner {
 public:
  Runner(const std::map<std::string, Program>& programs,
         Val3ReadApplication& app, const Val3Limits& limits)
      : programs_(programs), app_(app), limits_(limits) {
    nums_ = app.data.nums;
    bools_ = app.data.bools;
    for (const auto& [name, v] : app.data.dios) dio_[name].assign(v.size(), 0);
  }

  void Run(const Program& p, int depth) {
    if (depth > limits_.max_call_depth) {
      throw Val3Error(
          p.file, 0, "call",
          "calls nested deeper than " + std::to_string(limits_.max_call_depth));
    }
    Frame f;
    f.program = &p;
    for (const auto& [name, size] : p.locals) f.locals[name].assign(size, 0);
    frames_.push_back(std::move(f));
    Block(p.code, depth);
    frames_.pop_back();
  }

 private:
  struct Frame {
    const Program* program = nullptr;
    std::map<std::string, std::vector<double>> locals;
  };

  [[noreturn]] void Fail(int line, const std::string& construct,
                         const std::string& message) const {
    throw Val3Error(frames_.back().program->file, line, construct, message);
  }

  void Block(const std::vector<Stmt>& code, int depth) {
    for (const Stmt& s : code) Execute(s, depth);
  }

  void Count(int line) {
    if (++steps_ > limits_.max_steps) {
      Fail(line, "loop",
           "the program runs more than " + std::to_string(limits_.max_steps) +
               " statements (an endless loop?)");
    }
  }

  std::uint32_t Index(const Expr& ref, std::size_t size, int line) {
    double i = 0;
    if (!ref.children.empty()) i = Eval(ref.children[0], line);
    if (i != std::floor(i) || i < 0 || i >= static_cast<double>(size)) {
      Fail(line, ref.name,
           "index " + FormatNumber(i) + " is outside " + ref.name + "'s size " +
               std::to_string(size));
    }
    return static_cast<std::uint32_t>(i);
  }
  static std::string FormatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
  }

  std::vector<double>& Storage(const Expr& ref, int line) {
    switch (ref.ref) {
      case RefKind::kLocal:
        return frames_.back().locals.at(ref.name);
      case RefKind::kNum:
        return nums_.at(ref.name);
      case RefKind::kBool:
        return bools_.at(ref.name);
      case RefKind::kDio:
        return dio_.at(ref.name);
      default:
        Fail(line, ref.name, ref.name + " has no value here");
    }
  }

  std::size_t SizeOf(const Expr& ref, int line) {
    const Val3Data& d = app_.data;
    switch (ref.ref) {
      case RefKind::kPoint:
        return d.points.at(ref.name).points.size();
      case RefKind::kJoint:
        return d.joints.at(ref.name).size();
      case RefKind::kTool:
        return d.tools.at(ref.name).size();
      case RefKind::kFrame:
        return d.frames.at(ref.name).size();
      case RefKind::kMdesc:
        return d.mdescs.at(ref.name).size();
      default:
        return Storage(ref, line).size();
    }
  }

  double Eval(const Expr& e, int line) {
    switch (e.op) {
      case Expr::kNumber:
        return e.number;
      case Expr::kRef: {
        if (e.ref == RefKind::kDio && app_.data.dios.at(e.name)[0].input) {
          Fail(line, e.name,
               "the input " + e.name +
                   " is read outside wait(): its value is not known before "
                   "the run");
        }
        std::vector<double>& v = Storage(e, line);
        return v[Index(e, v.size(), line)];
      }
      case Expr::kSize:
        return static_cast<double>(SizeOf(e.children[0], line));
      case Expr::kNeg:
        return -Eval(e.children[0], line);
      case Expr::kNot:
        return Eval(e.children[0], line) == 0 ? 1 : 0;
      default:
        break;
    }
    const double a = Eval(e.children[0], line);
    if (e.op == Expr::kAnd && a == 0) return 0;
    if (e.op == Expr::kOr && a != 0) return 1;
    const double b = Eval(e.children[1], line);
    switch (e.op) {
      case Expr::kAdd:
        return a + b;
      case Expr::kSub:
        return a - b;
      case Expr::kMul:
        return a * b;
      case Expr::kDiv:
        if (b == 0) Fail(line, "/", "division by zero");
        return a / b;
      case Expr::kEq:
        return a == b;
      case Expr::kNe:
        return a != b;
      case Expr::kLt:
        return a < b;
      case Expr::kLe:
        return a <= b;
      case Expr::kGt:
        return a > b;
      case Expr::kGe:
        return a >= b;
      case Expr::kAnd:
      case Expr::kOr:
        return b != 0;
      default:
        Fail(line, "expression", "bad expression");
    }
  }

  Val3Step NewStep(Val3Step::Kind kind, int line) {
    if (app_.steps.size() >= limits_.max_motions) {
      Fail(line, "motion",
           "the program asks for more than " +
               std::to_string(limits_.max_motions) + " motions and I/O steps");
    }
    Val3Step s;
    s.kind = kind;
    s.file = frames_.back().program->file_index;
    s.line = static_cast<std::uint32_t>(line);
    return s;
  }

  // The key string of a data map (stable storage for the step's views).
  template <typename Map>
  static std::string_view Key(const Map& m, const std::string& name) {
    return m.find(name)->first;
  }

  // A wait on an input: `dio`, `!dio`, `dio == b`, `dio != b`, `b == dio`.
  bool WaitOnInput(const Expr& c, int line) {
    const Expr* io = nullptr;
    bool value = true;
    auto is_input = [&](const Expr& e) {
      return e.op == Expr::kRef && e.ref == RefKind::kDio &&
             app_.data.dios.at(e.name)[0].input;
    };
    auto constant = [&](const Expr& e, bool& out) {
      if (e.op != Expr::kNumber || (e.number != 0 && e.number != 1))
        return false;
      out = e.number != 0;
      return true;
    };
    bool k = false;
    if (is_input(c)) {
      io = &c;
    } else if (c.op == Expr::kNot && is_input(c.children[0])) {
      io = &c.children[0];
      value = false;
    } else if ((c.op == Expr::kEq || c.op == Expr::kNe) &&
               c.children.size() == 2) {
      if (is_input(c.children[0]) && constant(c.children[1], k)) {
        io = &c.children[0];
      } else if (is_input(c.children[1]) && constant(c.children[0], k)) {
        io = &c.children[1];
      }
      value = c.op == Expr::kEq ? k : !k;
    }
    if (!io) return false;
    Val3Step s = NewStep(Val3Step::Kind::kWaitDio, line);
    s.dio = Key(app_.data.dios, io->name);
    s.dio_index = Index(*io, app_.data.dios.at(io->name).size(), line);
    s.value = value;
    app_.steps.push_back(s);
    return true;
  }

  void Execute(const Stmt& s, int depth) {
    Count(s.line);
    switch (s.kind) {
      case Stmt::kNoop:
        return;
      case Stmt::kMove: {
        Val3Step st = NewStep(
            s.linear ? Val3Step::Kind::kMoveL : Val3Step::Kind::kMoveJ, s.line);
        const Expr& p = s.args[0];
        st.joint_target = p.ref == RefKind::kJoint;
        if (st.joint_target) {
          st.array = Key(app_.data.joints, p.name);
        } else {
          st.array = Key(app_.data.points, p.name);
        }
        st.index = Index(p, SizeOf(p, s.line), s.line);
        st.tool = Key(app_.data.tools, s.args[1].name);
        st.tool_index = Index(s.args[1], SizeOf(s.args[1], s.line), s.line);
        st.mdesc = Key(app_.data.mdescs, s.args[2].name);
        st.mdesc_index = Index(s.args[2], SizeOf(s.args[2], s.line), s.line);
        app_.steps.push_back(st);
        return;
      }
      case Stmt::kWaitEndMove:
        app_.steps.push_back(NewStep(Val3Step::Kind::kWaitEndMove, s.line));
        return;
      case Stmt::kWait: {
        if (WaitOnInput(s.args[0], s.line)) return;
        if (Eval(s.args[0], s.line) == 0) {
          Fail(s.line, "wait",
               "wait() for a condition no input can make true: the program "
               "would stop here");
        }
        return;
      }
      case Stmt::kAssign: {
        const Expr& t = s.args[0];
        const double v = Eval(s.args[1], s.line);
        if (t.ref == RefKind::kDio) {
          const Val3Dio& io = app_.data.dios.at(t.name)[0];
          if (io.input) Fail(s.line, t.name, "writing the input " + t.name);
          if (v != 0 && v != 1)
            Fail(s.line, t.name, "a dio takes true or false");
          Val3Step st = NewStep(Val3Step::Kind::kSetDio, s.line);
          st.dio = Key(app_.data.dios, t.name);
          st.dio_index = Index(t, app_.data.dios.at(t.name).size(), s.line);
          st.value = v != 0;
          dio_.at(t.name)[st.dio_index] = v;
          app_.steps.push_back(st);
          return;
        }
        std::vector<double>& store = Storage(t, s.line);
        store[Index(t, store.size(), s.line)] =
            t.ref == RefKind::kBool ? (v != 0 ? 1 : 0) : v;
        return;
      }
      case Stmt::kFor: {
        const Expr& var = s.args[0];
        const double from = Eval(s.args[1], s.line);
        const double to = Eval(s.args[2], s.line);
        const double step = Eval(s.args[3], s.line);
        if (step == 0) Fail(s.line, "step", "a for loop of step 0");
        std::vector<double>& store = Storage(var, s.line);
        const std::uint32_t slot = Index(var, store.size(), s.line);
        store[slot] = from;
        for (;;) {
          // The body may reassign the variable; VAL3 tests it each time.
          std::vector<double>& cur = Storage(var, s.line);
          const double i = cur[slot];
          if (step > 0 ? i > to : i < to) break;
          Block(s.body, depth);
          Count(s.line);
          Storage(var, s.line)[slot] += step;
        }
        return;
      }
      case Stmt::kWhile:
        while (Eval(s.args[0], s.line) != 0) {
          Block(s.body, depth);
          Count(s.line);
        }
        return;
      case Stmt::kIf:
        Block(Eval(s.args[0], s.line) != 0 ? s.body : s.orelse, depth);
        return;
      case Stmt::kCall:
        Run(programs_.at(s.callee), depth + 1);
        return;
    }
  }

  const std::map<std::string, Program>& programs_;
  Val3ReadApplication& app_;
  const Val3Limits& limits_;
  std::vector<Frame> frames_;
  std::map<std::string, std::vector<double>> nums_, bools_, dio_;
  std::size_t steps_ = 0;
};

// A file name of a project: a plain name in the application's folder.
void CheckFileName(const XmlReader& x, int line, const std::string& name,
                   std::string_view ext) {
  bool ok = !name.empty() && name.size() <= 128 && name.ends_with(ext) &&
            name.front() != '.';
  for (char c : name) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                       (c >= '0' && c <= '9') || c == '_' || c == '-' ||
                       c == '.';
    if (!plain) ok = false;
  }
  if (name.find("..") != std::string::npos) ok = false;
  if (!ok) {
    x.FailAt(line, "file",
             "file=\"" + name.substr(0, 60) + "\" is not a " +
                 std::string(ext) + " file of the application's folder");
  }
}

// The elements of all the arrays of `d`.
std::size_t ValueCount(const Val3Data& d) {
  std::size_t n = 0;
  for (const auto& [k, v] : d.points) n += v.points.size();
  for (const auto& [k, v] : d.joints) n += v.size();
  for (const auto& [k, v] : d.tools) n += v.size();
  for (const auto& [k, v] : d.frames) n += v.size();
  for (const auto& [k, v] : d.mdescs) n += v.size();
  for (const auto& [k, v] : d.dios) n += v.size();
  for (const auto& [k, v] : d.nums) n += v.size();
  for (const auto& [k, v] : d.bools) n += v.size();
  return n;
}

}  // namespace

Val3ReadApplication ReadVal3Application(const Val3FileSource& files,
                                        const std::string& project_file,
                                        const std::string& prefix,
                                        const Val3Limits& limits) {
  const std::string pjx = prefix + project_file;
  const std::optional<std::string_view> project = files(project_file);
  if (!project) throw Val3Error(pjx, 0, "file", "the project file is missing");
  XmlReader x(*project, pjx);
  XmlEvent e;
  ExpectRoot(x, e, "Project", "http://www.staubli.com/robotics/VAL3/Project/");
  std::vector<std::pair<int, std::string>> program_files, data_files;
  std::set<std::string> sections;
  for (;;) {
    XmlEvent s = x.Next();
    if (s.kind == XmlEvent::kEnd) break;
    if (s.kind != XmlEvent::kStart) x.FailAt(s.line, "CDATA", "stray CDATA");
    const std::string section(s.name);
    if (!sections.insert(section).second)
      x.FailAt(s.line, "<" + section + ">", "<" + section + "> twice");
    if (section == "Parameters") {
      ExpectEnd(x, s);
      continue;
    }
    const bool programs = section == "Programs";
    const bool database = section == "Database";
    if (section == "Libraries") {
      if (!s.empty) {
        const XmlEvent l = x.Next();
        if (l.kind != XmlEvent::kEnd) {
          x.FailAt(l.line, "<" + std::string(l.name) + ">",
                   "a library (another application's code) is outside the "
                   "subset read");
        }
      } else {
        x.Next();
      }
      continue;
    }
    if (!programs && !database) {
      x.FailAt(s.line, "<" + section + ">",
               "element <" + section +
                   "> of a project is outside the subset read (Parameters, "
                   "Programs, Database, Libraries)");
    }
    if (s.empty) {
      x.Next();
      continue;
    }
    for (;;) {
      XmlEvent f = x.Next();
      if (f.kind == XmlEvent::kEnd) break;
      const char* child = programs ? "Program" : "Data";
      if (f.kind != XmlEvent::kStart || f.name != child) {
        x.FailAt(f.line, "<" + std::string(f.name) + ">",
                 "<" + section + "> holds <" + child + "> elements only");
      }
      const std::string& file = Required(x, f, "file");
      CheckFileName(x, f.line, file, programs ? ".pgx" : ".dtx");
      (programs ? program_files : data_files).emplace_back(f.line, file);
      if (program_files.size() > limits.max_programs)
        x.FailAt(f.line, "Program", "too many programs");
      ExpectEnd(x, f);
    }
  }
  ExpectEof(x);
  Val3ReadApplication app;
  app.name = project_file.substr(0, project_file.size() - 4);
  if (data_files.size() > 8) x.FailAt(0, "Data", "too many data files");
  std::size_t values = 0;
  for (const auto& entry : data_files) {
    // Not a structured binding: the lambda below names the file (clang).
    const int line = entry.first;
    const std::string& file = entry.second;
    const std::optional<std::string_view> text = files(file);
    if (!text) {
      x.FailAt(line, file, "the data file " + prefix + file + " is missing");
    }
    Val3Limits left = limits;
    left.max_values = limits.max_values - values;
    Val3Data d = ReadVal3Data(*text, prefix + file, left);
    auto merge = [&](auto& into, auto& from) {
      for (auto& [name, v] : from) {
        if (!into.emplace(name, std::move(v)).second) {
          throw Val3Error(prefix + file, 0, name,
                          "data " + name + " declared in two data files");
        }
      }
    };
    merge(app.data.points, d.points);
    merge(app.data.joints, d.joints);
    merge(app.data.tools, d.tools);
    merge(app.data.frames, d.frames);
    merge(app.data.mdescs, d.mdescs);
    merge(app.data.dios, d.dios);
    merge(app.data.nums, d.nums);
    merge(app.data.bools, d.bools);
    values = ValueCount(app.data);
  }
  // The programs: their names first (a call may name a later one).
  std::map<std::string, Program> programs;
  std::set<std::string> names;
  std::vector<std::pair<int, std::string_view>> texts;
  for (const auto& [line, file] : program_files) {
    const std::optional<std::string_view> text = files(file);
    if (!text) {
      x.FailAt(line, file, "the program file " + prefix + file + " is missing");
    }
    names.insert(file.substr(0, file.size() - 4));
    texts.emplace_back(line, *text);
  }
  for (std::size_t i = 0; i < program_files.size(); ++i) {
    const std::string file = prefix + program_files[i].second;
    Program p = ReadProgram(texts[i].second, file, app.data, names);
    if (p.name + ".pgx" != program_files[i].second) {
      throw Val3Error(file, 0, p.name,
                      "the program " + p.name + " is in " + file +
                          ": SRS names a program's file after it");
    }
    p.file_index = static_cast<std::uint16_t>(app.files.size());
    app.files.push_back(file);
    programs.emplace(p.name, std::move(p));
  }
  const auto start = programs.find("start");
  if (start == programs.end()) {
    x.FailAt(0, "start", "the project has no start program");
  }
  Runner runner(programs, app, limits);
  runner.Run(start->second, 0);
  return app;
}

}  // namespace utcell::programs
