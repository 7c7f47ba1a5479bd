#include "pipeline_graph.hpp"

#include <algorithm>
#include <charconv>
#include <functional>
#include <map>
#include <queue>
#include <set>

#include "granpipe/mean_field.hpp"

namespace granpipe {

namespace {
const char* kFrame = "frame";

bool is_integer_text(const std::string& s) {
  if (s.empty()) return false;
  size_t k = (s[0] == '-' || s[0] == '+') ? 1 : 0;
  if (k == s.size()) return false;
  for (; k < s.size(); ++k)
    if (!std::isdigit(static_cast<unsigned char>(s[k]))) return false;
  return true;
}

std::string describe_table(const TableSpec& t) {
  std::string s = std::string(row_kind_name(t.row_kind)) + " table (";
  for (size_t k = 0; k < t.columns.size(); ++k) s += (k ? ", " : "") + t.columns[k].name;
  return s + ")";
}

/// Why output `out` cannot feed input `in`, or "" when it can.
std::string schema_mismatch(const TableSpec& in, const TableSpec& out) {
  if (in.row_kind != out.row_kind)
    return "expects a " + std::string(row_kind_name(in.row_kind)) + " table, got a " +
           std::string(row_kind_name(out.row_kind)) + " table";
  for (const auto& c : in.columns) {
    const ColumnSpec* o = out.find(c.name);
    if (!o) {
      if (c.required)
        return "needs column '" + c.name + "', which " + describe_table(out) + " lacks";
      continue;
    }
    if (o->dtype != c.dtype || o->shape != c.shape)
      return "column '" + c.name + "' must be " + std::string(shape_name(c.shape)) + " " +
             std::string(dtype_name(c.dtype)) + ", producer gives " +
             std::string(shape_name(o->shape)) + " " + std::string(dtype_name(o->dtype));
  }
  return "";
}
}  // namespace

ParamValue param_from_yaml(const YAML::Node& v, const ParamSpec& spec,
                           const std::filesystem::path& file, const std::string& node) {
  const Mark m = mark_of(v);
  auto bad = [&](const std::string& why) -> ParamValue {
    pipeline_error(file, m, "node '" + node + "': parameter '" + spec.name + "' " + why);
  };
  if (!v.IsScalar())
    return bad("must be a single " + std::string(param_type_name(spec.type)) + " value");
  const std::string s = v.as<std::string>();
  ParamValue out;
  switch (spec.type) {
    case ParamType::kBool:
      if (s == "true" || s == "True" || s == "yes")
        out = true;
      else if (s == "false" || s == "False" || s == "no")
        out = false;
      else
        return bad("must be true or false (got '" + s + "')");
      break;
    case ParamType::kInt: {
      if (!is_integer_text(s)) return bad("must be an integer (got '" + s + "')");
      std::int64_t i = 0;
      const char* first = s.data() + (s[0] == '+');  // from_chars takes no '+'
      const auto [end, ec] = std::from_chars(first, s.data() + s.size(), i);
      if (ec != std::errc() || end != s.data() + s.size())
        return bad("must be an integer within 64 bits (got '" + s + "')");
      out = i;
      break;
    }
    case ParamType::kFloat:
      try {
        size_t used = 0;
        const double d = std::stod(s, &used);
        if (used != s.size()) return bad("must be a number (got '" + s + "')");
        out = d;
      } catch (const std::exception&) {
        return bad("must be a number (got '" + s + "')");
      }
      break;
    case ParamType::kString:
      out = s;
      break;
  }
  const std::string why = check_param(spec, out);
  if (!why.empty()) return bad(why);
  return out;
}

Dag build_dag(const PipelineSpec& spec, const PluginRegistry& registry,
              const io::SourceInfo* source) {
  const auto& file = spec.file;
  std::map<std::string, int> index;
  for (size_t k = 0; k < spec.nodes.size(); ++k) index[spec.nodes[k].name] = static_cast<int>(k);
  std::vector<std::string> node_names;
  for (const auto& n : spec.nodes) node_names.push_back(n.name);

  // Plugins, parameters.
  std::vector<DagNode> all(spec.nodes.size());
  std::vector<std::string> plugin_ids;
  for (const auto* m : registry.all()) plugin_ids.push_back(m->spec.id);
  for (size_t k = 0; k < spec.nodes.size(); ++k) {
    const NodeSpec& ns = spec.nodes[k];
    DagNode& dn = all[k];
    dn.name = ns.name;
    dn.measure = registry.find(ns.plugin);
    if (!dn.measure && !registry.refused().empty())
      registry.not_found(ns.plugin, file.string() + ":" + std::to_string(ns.plugin_mark.line) +
                                        ":" + std::to_string(ns.plugin_mark.column) + ": node '" +
                                        ns.name + "': ");
    if (!dn.measure) {
      const std::string near = nearest_name(ns.plugin, plugin_ids);
      std::string where;
      for (const auto& d : registry.searched()) where += (where.empty() ? "" : ", ") + d.string();
      pipeline_error(file, ns.plugin_mark,
                     "node '" + ns.name + "': unknown plugin '" + ns.plugin + "'" +
                         (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                         "; plugin path: " + (where.empty() ? "empty" : where));
    }
    const MeasureSpec& ms = dn.measure->spec;
    std::vector<std::string> pnames;
    for (const auto& p : ms.params) pnames.push_back(p.name);
    for (const auto& kv : ns.params) {
      const auto& [key, value] = kv;  // (clang 14 cannot capture a structured binding)
      auto it = std::find_if(ms.params.begin(), ms.params.end(),
                             [&](const ParamSpec& p) { return p.name == kv.first; });
      if (it == ms.params.end()) {
        const std::string near = nearest_name(key, pnames);
        std::string list;
        for (const auto& p : pnames) list += (list.empty() ? "" : ", ") + p;
        pipeline_error(file, ns.param_marks.at(key),
                       "node '" + ns.name + "': plugin '" + ms.id + "' has no parameter '" + key +
                           "'" + (near.empty() ? "" : " (did you mean '" + near + "'?)") +
                           "; parameters: " + (list.empty() ? "none" : list));
      }
      dn.params.set(key, param_from_yaml(value, *it, file, ns.name));
    }
    for (const auto& p : ms.params)
      if (!dn.params.has(p.name)) dn.params.set(p.name, p.default_value);
  }

  // Inputs.
  std::vector<std::vector<int>> deps(spec.nodes.size());
  for (size_t k = 0; k < spec.nodes.size(); ++k) {
    const NodeSpec& ns = spec.nodes[k];
    DagNode& dn = all[k];
    const MeasureSpec& ms = dn.measure->spec;
    for (const auto& ref : ns.inputs)
      if (!std::any_of(ms.inputs.begin(), ms.inputs.end(),
                       [&](const TableSpec& t) { return t.name == ref.port; })) {
        std::vector<std::string> ports;
        for (const auto& t : ms.inputs) ports.push_back(t.name);
        const std::string near = nearest_name(ref.port, ports);
        pipeline_error(file, ref.mark,
                       "node '" + ns.name + "': plugin '" + ms.id + "' has no input '" + ref.port +
                           "'" + (near.empty() ? "" : " (did you mean '" + near + "'?)"));
      }
    for (const auto& port : ms.inputs) {
      auto it = std::find_if(ns.inputs.begin(), ns.inputs.end(),
                             [&](const InputRef& r) { return r.port == port.name; });
      InputRef ref;
      if (it != ns.inputs.end())
        ref = *it;
      else if (port.name == "particles" || port.name == "contacts" ||
               port.name == kMeanFieldTable)  // the frame's tables, by their port's name
        ref = {port.name, kFrame, port.name, ns.mark};
      else if (port.optional)
        continue;
      else
        pipeline_error(file, ns.mark,
                       "node '" + ns.name + "': input '" + port.name + "' of plugin '" + ms.id +
                           "' is not connected (add inputs: {" + port.name + ": NODE.OUTPUT})");
      ResolvedInput ri{port.name, -1, ref.output};
      if (ref.node == kFrame) {
        if (ref.output != "particles" && ref.output != "contacts" && ref.output != kMeanFieldTable)
          pipeline_error(file, ref.mark,
                         "node '" + ns.name +
                             "': the frame has tables 'particles', 'contacts' and 'mean_field', "
                             "not '" +
                             ref.output + "'");
        const RowKind want = ref.output == "particles"  ? RowKind::kParticle
                             : ref.output == "contacts" ? RowKind::kContact
                                                        : RowKind::kFrame;
        if (port.row_kind != want)
          pipeline_error(file, ref.mark,
                         "node '" + ns.name + "': input '" + port.name + "' expects a " +
                             std::string(row_kind_name(port.row_kind)) + " table, frame." +
                             ref.output + " is a " + std::string(row_kind_name(want)) + " table");
      } else {
        auto pi = index.find(ref.node);
        if (pi == index.end()) {
          const std::string near = nearest_name(ref.node, node_names);
          pipeline_error(file, ref.mark,
                         "node '" + ns.name + "': input '" + port.name + "' names node '" +
                             ref.node + "', which does not exist" +
                             (near.empty() ? "" : " (did you mean '" + near + "'?)"));
        }
        const MeasureSpec& producer = all[pi->second].measure->spec;
        if (ref.output.empty()) {
          std::vector<std::string> matches;
          for (const auto& o : producer.outputs)
            if (schema_mismatch(port, o).empty()) matches.push_back(o.name);
          if (matches.size() != 1) {
            std::string list;
            for (const auto& o : producer.outputs) list += (list.empty() ? "" : ", ") + o.name;
            pipeline_error(file, ref.mark,
                           "node '" + ns.name + "': input '" + port.name + "': node '" + ref.node +
                               "' has " + std::to_string(matches.size()) +
                               " outputs that fit; name one as '" + ref.node +
                               ".OUTPUT' (outputs: " + list + ")");
          }
          ri.output = matches[0];
        } else {
          auto o = std::find_if(producer.outputs.begin(), producer.outputs.end(),
                                [&](const TableSpec& t) { return t.name == ref.output; });
          if (o == producer.outputs.end()) {
            std::vector<std::string> outs;
            for (const auto& t : producer.outputs) outs.push_back(t.name);
            const std::string near = nearest_name(ref.output, outs);
            pipeline_error(file, ref.mark,
                           "node '" + ns.name + "': node '" + ref.node + "' has no output '" +
                               ref.output + "'" +
                               (near.empty() ? "" : " (did you mean '" + near + "'?)"));
          }
          const std::string why = schema_mismatch(port, *o);
          if (!why.empty())
            pipeline_error(file, ref.mark,
                           "node '" + ns.name + "': input '" + port.name + "' <- " + ref.node +
                               "." + ref.output + ": schema mismatch: " + why);
        }
        ri.producer = pi->second;
        deps[k].push_back(pi->second);
      }
      dn.inputs.push_back(ri);
    }
  }

  // Cycles (Kahn), reported as the node names around one cycle.
  const size_t n = spec.nodes.size();
  std::vector<int> indeg(n, 0), order;
  std::vector<std::vector<int>> users(n);
  for (size_t k = 0; k < n; ++k)
    for (int d : deps[k]) {
      ++indeg[k];
      users[d].push_back(static_cast<int>(k));
    }
  // File order among the ready nodes: a min-heap keeps this O(n log n) for a file of 10^5 nodes.
  std::priority_queue<int, std::vector<int>, std::greater<>> ready;
  for (size_t k = 0; k < n; ++k)
    if (indeg[k] == 0) ready.push(static_cast<int>(k));
  while (!ready.empty()) {
    const int v = ready.top();
    ready.pop();
    order.push_back(v);
    for (int u : users[v])
      if (--indeg[u] == 0) ready.push(u);
  }
  if (order.size() != n) {
    int start = 0;
    while (indeg[start] == 0) ++start;
    std::vector<int> path{start};
    std::set<int> onpath{start};
    int cur = start;
    while (true) {
      int next = -1;
      for (int d : deps[cur])
        if (indeg[d] > 0) {
          next = d;
          break;
        }
      if (onpath.count(next)) {
        std::string cycle = spec.nodes[next].name;
        bool in = false;
        for (int v : path) {
          if (v == next) in = true;
          if (in && v != next) cycle = spec.nodes[v].name + " -> " + cycle;
        }
        cycle = spec.nodes[next].name + " -> " + cycle;
        pipeline_error(file, spec.nodes[next].mark, "the nodes form a cycle: " + cycle);
      }
      path.push_back(next);
      onpath.insert(next);
      cur = next;
    }
  }

  // Wanted outputs and pruning.
  std::vector<bool> needed(n, false);
  for (const auto& [w, m] : spec.output.want) {
    const auto dot = w.find('.');
    const std::string node = w.substr(0, dot);
    auto it = index.find(node);
    if (it == index.end()) {
      const std::string near = nearest_name(node, node_names);
      pipeline_error(file, m,
                     "output.want names node '" + node + "', which does not exist" +
                         (near.empty() ? "" : " (did you mean '" + near + "'?)"));
    }
    DagNode& dn = all[it->second];
    if (dot == std::string::npos) {
      for (const auto& o : dn.measure->spec.outputs) dn.written_outputs.push_back(o.name);
    } else {
      const std::string out = w.substr(dot + 1);
      const auto& outs = dn.measure->spec.outputs;
      if (std::none_of(outs.begin(), outs.end(), [&](const TableSpec& t) { return t.name == out; }))
        pipeline_error(file, m, "output.want: node '" + node + "' has no output '" + out + "'");
      if (std::find(dn.written_outputs.begin(), dn.written_outputs.end(), out) ==
          dn.written_outputs.end())
        dn.written_outputs.push_back(out);
    }
    // An explicit stack: a chain of 10^5 nodes would overflow the call stack by recursion.
    std::vector<int> todo{it->second};
    while (!todo.empty()) {
      const int v = todo.back();
      todo.pop_back();
      if (needed[v]) continue;
      needed[v] = true;
      todo.insert(todo.end(), deps[v].begin(), deps[v].end());
    }
  }

  Dag dag;
  dag.columns.all = false;
  std::map<int, int> new_index;
  for (int v : order) {
    if (!needed[v]) {
      dag.pruned.push_back(all[v].name);
      continue;
    }
    new_index[v] = static_cast<int>(dag.nodes.size());
    dag.nodes.push_back(all[v]);
  }
  for (auto& dn : dag.nodes)
    for (auto& in : dn.inputs) {
      if (in.producer >= 0) {
        in.producer = new_index.at(in.producer);
        continue;
      }
      const TableSpec& port =
          *std::find_if(dn.measure->spec.inputs.begin(), dn.measure->spec.inputs.end(),
                        [&](const TableSpec& t) { return t.name == in.port; });
      if (in.output == kMeanFieldTable) continue;  // made by the host from FrameInfo
      const bool contacts = in.output == "contacts";
      if (contacts) dag.columns.contacts = true;
      for (const auto& c : port.columns) {
        (contacts ? dag.columns.contact_columns : dag.columns.particle_columns).insert(c.name);
        if (!source) continue;
        const auto& have = contacts ? source->contact_columns : source->particle_columns;
        const bool builtin = contacts && (c.name == contact_col::kI || c.name == contact_col::kJ);
        const bool present =
            builtin || std::any_of(have.begin(), have.end(),
                                   [&](const ColumnSpec& s) { return s.name == c.name; });
        if (contacts && !source->has_contacts && (c.required || !port.optional)) {
          const NodeSpec& ns = spec.nodes[index.at(dn.name)];
          pipeline_error(file, ns.mark,
                         "node '" + dn.name + "' (plugin '" + dn.measure->spec.id +
                             "') needs the frame's contacts, but " + source->path +
                             " has no contact table");
        }
        if (!present && c.required) {
          std::string list;
          for (const auto& s : have) list += (list.empty() ? "" : ", ") + s.name;
          const NodeSpec& ns = spec.nodes[index.at(dn.name)];
          pipeline_error(file, ns.mark,
                         "node '" + dn.name + "' (plugin '" + dn.measure->spec.id + "') needs " +
                             (contacts ? "contact" : "particle") + " column '" + c.name +
                             "', which " + source->path +
                             " lacks (it has: " + (list.empty() ? "none" : list) + ")");
        }
      }
    }
  return dag;
}

}  // namespace granpipe
