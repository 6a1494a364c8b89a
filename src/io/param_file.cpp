#include "io/param_file.hpp"

#include <algorithm>
#include <set>

#include <sstream>

#include "io/text_file.hpp"
#include "io/toml_util.hpp"

namespace uicfit::io {

const SectionSpec* ParamSchema::section(const std::string& path) const {
  for (const auto& s : sections)
    if (s.path == path) return &s;
  return nullptr;
}

std::optional<double> ParamFile::get(const std::string& section, const std::string& name) const {
  auto s = values.find(section);
  if (s == values.end()) return std::nullopt;
  auto v = s->second.find(name);
  if (v == s->second.end()) return std::nullopt;
  return v->second;
}

double ParamFile::get_or_default(const ParamSchema& schema, const std::string& section,
                                 const std::string& name) const {
  if (auto v = get(section, name)) return *v;
  const SectionSpec* s = schema.section(section);
  if (s && !s->falls_back_to.empty()) return get_or_default(schema, s->falls_back_to, name);  // a per-position section's key
  const ParamSpec* p = s ? find_spec(s->params, name) : nullptr;
  if (!p) throw Error("internal: no parameter '" + name + "' in section [" + section + "]");
  return p->default_value;
}

std::string ParamFile::choice_or_default(const ParamSchema& schema, const std::string& section,
                                         const std::string& name) const {
  if (auto s = choices.find(section); s != choices.end())
    if (auto v = s->second.find(name); v != s->second.end()) return v->second;
  const SectionSpec* sec = schema.section(section);
  if (sec && !sec->falls_back_to.empty()) return choice_or_default(schema, sec->falls_back_to, name);
  const ChoiceSpec* c = sec ? find_choice(sec->choices, name) : nullptr;
  if (!c) throw Error("internal: no choice '" + name + "' in section [" + section + "]");
  return std::string(c->default_value);
}

namespace {

bool is_declared(const ParamSchema& schema, const std::string& dotted) {
  const auto dot = dotted.rfind('.');
  if (dot == std::string::npos) return false;
  const SectionSpec* sec = schema.section(dotted.substr(0, dot));
  const std::string key = dotted.substr(dot + 1);
  return sec && (find_spec(sec->params, key) || find_choice(sec->choices, key));
}

bool is_prefix_of_section(const ParamSchema& schema, const std::string& path) {
  for (const auto& s : schema.sections)
    if (s.path.size() > path.size() && s.path.compare(0, path.size(), path) == 0 &&
        s.path[path.size()] == '.')
      return true;
  return false;
}

std::string allowed_here(const ParamSchema& schema, const SectionSpec* sec, const std::string& path) {
  std::string list;
  auto add = [&](std::string_view s) { list += (list.empty() ? "" : ", ") + std::string(s); };
  if (sec) {
    for (const auto& p : sec->params) add(p.name);
    for (const auto& c : sec->choices) add(c.name);
  }
  for (const auto& s : schema.sections) {
    const std::string prefix = path.empty() ? "" : path + ".";
    if (s.path.compare(0, prefix.size(), prefix) == 0) {
      std::string rest = s.path.substr(prefix.size());
      add("[" + rest.substr(0, rest.find('.')) + "]");
    }
  }
  if (path.empty()) add("[meta]");
  return list;
}

void read_table(const TomlDoc& doc, const toml::table& t, const std::string& path,
                const ParamSchema& schema, ParamFile& out) {
  const SectionSpec* sec = schema.section(path);
  for (const auto& [k, node] : t) {
    const std::string key(k.str());
    const std::string sub = path.empty() ? key : path + "." + key;
    if (path.empty() && key == "meta") {
      if (!node.is_table()) throw Error(doc.where(&node, "meta"), "expected a table [meta]");
      for (const auto& [mk, mv] : *node.as_table()) {
        const std::string mkey(mk.str());
        bool ok = false;
        for (const auto& a : schema.meta_keys) ok = ok || a == mkey;
        if (!ok) {
          std::string list;
          for (const auto& a : schema.meta_keys) list += (list.empty() ? "" : ", ") + a;
          throw Error(doc.where(&mv, "meta." + mkey), "unknown key '" + mkey + "' in [meta]: expected one of " + list);
        }
        if (!mv.is_string()) throw Error(doc.where(&mv, "meta." + mkey), "expected a string");
        out.meta[mkey] = std::string(mv.as_string()->get());
      }
      continue;
    }
    if (path.empty() && key == "sources" && schema.allow_sources) {
      if (!node.is_table()) throw Error(doc.where(&node, "sources"), "expected a table [sources]");
      std::vector<std::pair<size_t, std::string>> at;
      for (const auto& [sk, sv] : *node.as_table()) {
        const std::string skey(sk.str());
        at.emplace_back(sv.source().begin.line, skey);
        if (!is_declared(schema, skey))
          throw Error(doc.where(&sv, "sources." + skey), "[sources] names '" + skey + "', which is no declared parameter");
        if (!sv.is_string()) throw Error(doc.where(&sv, "sources." + skey), "expected a string");
        out.sources[skey] = std::string(sv.as_string()->get());
      }
      std::sort(at.begin(), at.end());
      for (auto& [line, k] : at) out.source_order.push_back(std::move(k));
      continue;
    }
    if (node.is_table()) {
      if (!schema.section(sub) && !is_prefix_of_section(schema, sub))
        throw Error(doc.where(&node, sub), "unknown table [" + sub + "]: expected one of " +
                                                allowed_here(schema, sec, path));
      read_table(doc, *node.as_table(), sub, schema, out);
      continue;
    }
    if (const ChoiceSpec* ch = sec ? find_choice(sec->choices, key) : nullptr) {
      if (!node.is_string()) throw Error(doc.where(&node, sub), "expected a string: " + ch->allowed_text());
      const std::string v(node.as_string()->get());
      if (!ch->admits(v))
        throw Error(doc.where(&node, sub), "unknown value '" + v + "' for '" + key + "': expected " + ch->allowed_text());
      out.choices[path][key] = v;
      continue;
    }
    const ParamSpec* spec = sec ? find_spec(sec->params, key) : nullptr;
    if (!spec)
      throw Error(doc.where(&node, sub), "unknown key '" + key + "'" +
                                             (path.empty() ? "" : " in [" + path + "]") +
                                             ": expected one of " + allowed_here(schema, sec, path));
    double v;
    if (node.is_floating_point()) v = node.as_floating_point()->get();
    else if (node.is_integer()) v = static_cast<double>(node.as_integer()->get());
    else throw Error(doc.where(&node, sub), "expected a number in " + std::string(spec->unit));
    validate(*spec, v, doc.where(&node, sub));
    out.values[path][key] = v;
  }
  if (sec) out.values[path];  // a present but empty section still counts as present
}

}  // namespace

ParamFile read_param_file(const std::filesystem::path& path, const ParamSchema& schema) {
  const TomlDoc doc = TomlDoc::parse_file(path);
  ParamFile out;
  read_table(doc, doc.root(), "", schema, out);
  for (const auto& s : schema.sections)
    if (s.required && !out.has(s.path))
      throw Error(Location{path.string(), std::nullopt, s.path}, "missing table [" + s.path + "]");
  return out;
}

namespace {
std::string toml_string(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\', o += c;
    else if (c == '\n') o += "\\n";
    else if (c == '\t') o += "\\t";
    else o += c;
  }
  return o + "\"";
}
}  // namespace

std::string format_param_file(const ParamFile& file, const ParamSchema& schema) {
  std::ostringstream o;
  if (!file.meta.empty()) {
    o << "[meta]\n";
    for (const auto& key : schema.meta_keys)
      if (auto it = file.meta.find(key); it != file.meta.end())
        o << key << " = " << toml_string(it->second) << "\n";
    o << "\n";
  }
  for (const auto& sec : schema.sections) {
    auto it = file.values.find(sec.path);
    if (it == file.values.end()) continue;
    o << "[" << sec.path << "]";
    if (!sec.doc.empty()) o << "  # " << sec.doc;
    o << "\n";
    if (auto ch = file.choices.find(sec.path); ch != file.choices.end())
      for (const auto& spec : sec.choices) {
        auto v = ch->second.find(std::string(spec.name));
        if (v == ch->second.end()) continue;
        std::string line = std::string(spec.name) + " = " + toml_string(v->second);
        if (line.size() < 28) line.resize(28, ' ');
        o << line << "  # " << spec.doc << " (" << spec.allowed_text() << ")\n";
      }
    for (const auto& spec : sec.params) {
      auto v = it->second.find(std::string(spec.name));
      if (v == it->second.end()) continue;
      std::string line = std::string(spec.name) + " = " + format_double(v->second);
      if (line.size() < 28) line.resize(28, ' ');
      o << line << "  # " << spec.unit << ", " << spec.doc << "\n";
    }
    o << "\n";
  }
  if (!file.sources.empty()) {
    o << "[sources]  # where each value comes from\n";
    std::set<std::string> done;
    for (const auto& k : file.source_order)
      if (auto it = file.sources.find(k); it != file.sources.end() && done.insert(k).second)
        o << toml_string(k) << " = " << toml_string(it->second) << "\n";
    for (const auto& [k, v] : file.sources)
      if (!done.count(k)) o << toml_string(k) << " = " << toml_string(v) << "\n";
  }
  return o.str();
}

void write_param_file(const std::filesystem::path& path, const ParamFile& file,
                      const ParamSchema& schema) {
  for (const auto& [sec_path, vals] : file.values) {
    const SectionSpec* sec = schema.section(sec_path);
    if (!sec) throw Error(Location{path.string()}, "internal: writing unknown section [" + sec_path + "]");
    for (const auto& [name, v] : vals) {
      const ParamSpec* spec = find_spec(sec->params, name);
      if (!spec) throw Error(Location{path.string()}, "internal: unknown key " + sec_path + "." + name);
      validate(*spec, v, Location{path.string(), std::nullopt, sec_path + "." + name});
    }
  }
  for (const auto& [sec_path, vals] : file.choices) {
    const SectionSpec* sec = schema.section(sec_path);
    for (const auto& [name, v] : vals) {
      const ChoiceSpec* c = sec ? find_choice(sec->choices, name) : nullptr;
      if (!c || !c->admits(v)) throw Error(Location{path.string()}, "internal: bad choice " + sec_path + "." + name + " = " + v);
    }
  }
  write_file_atomic(path, format_param_file(file, schema));
}

}  // namespace uicfit::io

namespace uicfit::io {

namespace {
// A table cell: '|' would end the cell.
std::string cell(std::string_view s) {
  std::string out;
  for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
  return out;
}
}  // namespace

std::string schema_markdown(const ParamSchema& schema) {
  std::string md;
  for (const auto& sec : schema.sections) {
    if (!sec.falls_back_to.empty()) {  // the keys of the common section, for one position
      md += "### `[" + sec.path + "]` (optional)\n\n" + cell(sec.doc) + ": the keys of `[" + sec.falls_back_to +
            "]`; a key it does not set is that section's.\n\n";
      continue;
    }
    md += "### `[" + sec.path + "]`" + (sec.required ? "" : " (optional)") + "\n\n" + cell(sec.doc) + ".\n\n";
    md += "| key | unit | default | admitted | meaning |\n|---|---|---|---|---|\n";
    for (const auto& p : sec.params)
      md += "| `" + std::string(p.name) + "` | " + cell(p.unit) + " | " + format_double(p.default_value) + " | " +
            cell(p.range_text()) + " | " + cell(p.doc) + " |\n";
    for (const auto& c : sec.choices)
      md += "| `" + std::string(c.name) + "` | choice | \"" + std::string(c.default_value) + "\" | " +
            cell(c.allowed_text()) + " | " + cell(c.doc) + " |\n";
    md += "\n";
  }
  if (!schema.meta_keys.empty()) {
    md += "### `[meta]` (optional)\n\nText keys: ";
    for (size_t i = 0; i < schema.meta_keys.size(); ++i) md += (i ? ", `" : "`") + schema.meta_keys[i] + "`";
    md += ".\n\n";
  }
  if (schema.allow_sources)
    md += "### `[sources]` (optional)\n\n`\"section.key\" = \"where the value comes from\"`, one line per value.\n\n";
  return md;
}

}  // namespace uicfit::io
