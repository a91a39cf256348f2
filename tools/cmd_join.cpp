// pdeanim join — the partial files of one plan (`pdeanim encode --plan P --frames A:B`)
// into one .pdeanim, checked to read back and to cover every segment once.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "codec/encode_file.h"
#include "codec/plan.h"
#include "format/pdeanim_format.h"
#include "tools/cli_check.h"
#include "tools/commands.h"
#include "tools/io/output_files.h"
#include "tools/plan_file.h"

namespace pdeanim::cli {

Status readPlanFile(const std::string& path, Encoded* plan, nlohmann::json* settings) {
  std::vector<uint8_t> bytes;
  PDEANIM_RETURN_IF_ERROR(readFile(path, &bytes));
  Encoded e;
  const Status st = readEncoded(bytes.data(), bytes.size(), &e);
  if (!st.ok()) return Status(st.code(), path + ": " + st.message());
  const nlohmann::json meta = nlohmann::json::parse(e.metadata_json, nullptr, false);
  if (!meta.is_object() || !meta.contains("plan") || !meta["plan"].is_object())
    return Status(ErrorCode::InvalidArgument, path + ": not a plan or a partial file (pdeanim plan writes a plan)");
  if (settings) *settings = meta["plan"];
  *plan = std::move(e);
  return Status();
}

namespace {

struct JoinArgs {
  std::vector<std::string> parts;
  std::string output, json_path;
  bool quiet = false;
};

int runJoin(const JoinArgs& args) {
  auto fail = [](const Status& st) {
    std::fprintf(stderr, "pdeanim join: %s\n", st.toString().c_str());
    return st.code() == ErrorCode::InvalidArgument ? 2 : 1;
  };
  std::vector<std::string> outputs = {args.output};
  if (!args.json_path.empty() && args.json_path != "-") outputs.push_back(args.json_path);
  Status st = io::checkOutputs(args.parts, outputs);
  if (!st.ok()) return fail(st);
  std::vector<Encoded> partials(args.parts.size());
  for (size_t i = 0; i < args.parts.size(); ++i) {
    st = readPlanFile(args.parts[i], &partials[i]);
    if (!st.ok()) return fail(st);
  }
  Encoded joined;
  st = joinPartials(partials, &joined);
  if (!st.ok()) return fail(st);
  partials.clear();
  // The file's metadata is the plan's without the "plan" object.
  nlohmann::json meta = nlohmann::json::parse(joined.metadata_json, nullptr, false);
  if (meta.is_object()) meta.erase("plan");
  EncodeResult r;
  st = serializeVerified(&joined, meta.dump(), &r);
  if (!st.ok()) return fail(st);
  io::OutputFiles out;
  st = out.stageBytes(args.output, r.bytes.data(), r.bytes.size());
  const double vf = static_cast<double>(joined.header.vertex_count) * joined.header.frame_count;
  nlohmann::json j;
  j["output"] = args.output;
  j["partials"] = args.parts.size();
  j["bytes"] = r.bytes.size();
  j["bpvf"] = 8.0 * r.bytes.size() / vf;
  j["segments"] = joined.header.segment_count;
  j["max_error_abs"] = joined.header.max_error;
  j["bound_abs"] = joined.header.error_bound;
  const std::string report = j.dump(2) + "\n";
  if (st.ok() && !args.json_path.empty() && args.json_path != "-")
    st = out.stageBytes(args.json_path, report.data(), report.size());
  if (st.ok()) st = out.commit();
  if (!st.ok()) return fail(st);
  if (args.json_path == "-") std::fputs(report.c_str(), stdout);
  if (!args.quiet && args.json_path != "-")
    std::printf("%s: %zu bytes, %.3f bpvf, %u segments from %zu partials, max error %.4g (bound %.4g scene units)\n",
                args.output.c_str(), r.bytes.size(), 8.0 * r.bytes.size() / vf, joined.header.segment_count,
                args.parts.size(), static_cast<double>(joined.header.max_error),
                static_cast<double>(joined.header.error_bound));
  return 0;
}

}  // namespace

void addJoinCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<JoinArgs>();
  CLI::App* sub = app.add_subcommand(
      "join", "Join the partial files of one plan (encode --plan P --frames A:B) into one .pdeanim");
  sub->add_option("partials", args->parts, "Partial files, in any order; every segment of the plan exactly once")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output", args->output, "Output .pdeanim (written atomically)")->required();
  sub->add_option("--json", args->json_path, "Write the report as JSON to this file ('-' = stdout)");
  sub->add_flag("--quiet", args->quiet, "No summary");
  sub->callback([args, exit_code] { *exit_code = runJoin(*args); });
}

}  // namespace pdeanim::cli
