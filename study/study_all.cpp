// `obscura study --all-scenes`: one study per scene and one page comparing their budgets (study.h).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/file_io.h"
#include "core/report_util.h"
#include "scene/scene.h"
#include "study/study.h"

namespace obscura {
namespace {
std::string fmt(const char* f, double v) { return format_number(f, v); }

// Budget cell text: the configuration and its time, or "none".
std::string cell(const StudyResult& r, const BudgetChoice& c) {
    if (!c.row) return "none";
    return study_row_label(r.rows[*c.row]) + ", " + fmt("%.2f", r.rows[*c.row].ms) + " ms";
}
}  // namespace

std::vector<StudyScene> study_all_scenes(const std::string& shared_dir) {
    // The built-in demo scenes, then shared scenes of different kinds and scales: a PBR asset
    // (DamagedHelmet), an architectural model (FZKHaus), a scanned mesh in OBJ (StanfordBunny) and
    // a vehicle with a hierarchy (CesiumMilkTruck).
    std::vector<StudyScene> out = {{"builtin:colonnade", "colonnade", true},
                                   {"builtin:cornell", "cornell", true},
                                   {"builtin:spheres", "spheres", true}};
    const std::pair<const char*, const char*> shared[] = {{"DamagedHelmet/glTF/DamagedHelmet.gltf", "DamagedHelmet"},
                                                          {"FZKHaus/FZKHaus.glb", "FZKHaus"},
                                                          {"StanfordBunny/stanford-bunny.obj", "StanfordBunny"},
                                                          {"CesiumMilkTruck/glTF/CesiumMilkTruck.gltf", "CesiumMilkTruck"}};
    for (const auto& [file, slug] : shared) {
        const std::string path = (shared_dir.empty() ? std::string("shared") : shared_dir) + "/scenes/" + file;
        std::error_code ec;
        out.push_back({path, slug, !shared_dir.empty() && std::filesystem::is_regular_file(path, ec)});
    }
    return out;
}

std::string find_shared_dir() {
    std::error_code ec;
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("OBSCURA_SHARED_DIR"); env && *env) candidates.push_back(env);
    candidates.push_back("../shared");
    candidates.push_back("shared");
    for (const std::string& d : candidates)
        if (std::filesystem::is_directory(d + "/scenes", ec)) return d;
    return {};
}

StudyAllResult run_study_all(const std::vector<StudyScene>& scenes, const StudySettings& settings) {
    StudyAllResult all;
    ensure_output_dir(settings.out);
    for (const StudyScene& sc : scenes) {
        if (!sc.present) {
            std::fprintf(stderr, "obscura study: skipping %s (absent)\n", sc.spec.c_str());
            all.skipped.push_back(sc.spec);
            continue;
        }
        StudySettings s = settings;
        s.out = settings.out + "/" + sc.slug;
        all.results.push_back(run_study(load_scene(sc.spec), s));
        all.scenes.push_back(sc);
    }
    nlohmann::json j;
    j["scenes"] = nlohmann::json::array();
    for (size_t i = 0; i < all.scenes.size(); ++i) {
        nlohmann::json study = nlohmann::json::parse(study_json(all.results[i]));
        j["scenes"].push_back({{"scene", all.results[i].scene},
                               {"page", all.scenes[i].slug + "/study.html"},
                               {"radius", all.results[i].radius},
                               {"radius_source", all.results[i].radius_source},
                               {"reference_mean_ao", all.results[i].reference.mean_ao},
                               {"budgets", study["budgets"]}});
    }
    j["skipped"] = all.skipped;
    write_text_file(settings.out + "/index.json", j.dump(2) + "\n");
    write_text_file(settings.out + "/index.html", study_index_html(all));
    write_text_file(settings.out + "/budgets.md", study_index_markdown(all));
    if (settings.progress)
        std::fprintf(stderr, "obscura study: wrote %s/index.html, index.json, budgets.md (%zu scenes, %zu skipped)\n", settings.out.c_str(),
                     all.scenes.size(), all.skipped.size());
    return all;
}

std::string study_index_html(const StudyAllResult& all) {
    std::string o;
    o += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>obscura study: every scene</title>\n";
    o += "<style>body{font-family:Helvetica,Arial,sans-serif;margin:24px;color:#222;max-width:1400px}"
         "table{border-collapse:collapse;font-size:13px;margin-bottom:18px}td,th{padding:3px 8px;border-bottom:1px solid #ddd;text-align:right}"
         "td:first-child,th:first-child{text-align:left}</style></head><body>\n";
    o += "<h1>AO study: which configuration for which error budget</h1>\n";
    o += "<p>Each cell: the cheapest configuration (AO pass time) whose RMSE against the scene's ray-traced reference is at most the "
         "budget; none when no configuration reaches it.</p>\n";
    o += "<h2>Every scene</h2>\n<table><tr><th>RMSE budget</th>";
    for (size_t i = 0; i < all.scenes.size(); ++i)
        o += "<th><a href=\"" + all.scenes[i].slug + "/study.html\">" + html_escape(all.scenes[i].slug) + "</a></th>";
    o += "</tr>\n";
    std::vector<std::vector<BudgetChoice>> tables;
    for (const StudyResult& r : all.results) tables.push_back(budget_table(r.rows));
    for (size_t b = 0; b < kStudyBudgets.size(); ++b) {
        o += "<tr><td>&le; " + fmt("%g", kStudyBudgets[b]) + "</td>";
        for (size_t i = 0; i < all.results.size(); ++i) o += "<td>" + html_escape(cell(all.results[i], tables[i][b])) + "</td>";
        o += "</tr>\n";
    }
    o += "</table>\n";
    for (size_t i = 0; i < all.scenes.size(); ++i) {
        const StudyResult& r = all.results[i];
        o += "<h2><a href=\"" + all.scenes[i].slug + "/study.html\">" + html_escape(r.scene) + "</a></h2>\n<p>" + std::to_string(r.width) +
             "x" + std::to_string(r.height) + ", AO radius " + fmt("%g", r.radius) + " (" + html_escape(r.radius_source) + "), reference mean O " +
             fmt("%.4f", r.reference.mean_ao) + ", " + std::to_string(r.rows.size()) + " configurations.</p>\n" + study_budget_html(r);
    }
    if (!all.skipped.empty()) {
        o += "<p>Skipped (absent):";
        for (const std::string& s : all.skipped) o.append(" ").append(html_escape(s));
        o += "</p>\n";
    }
    o += "</body></html>\n";
    return o;
}

std::string study_index_markdown(const StudyAllResult& all) {
    std::string o = "| RMSE budget |";
    for (const StudyScene& sc : all.scenes) o.append(" ").append(sc.slug).append(" |");
    o += "\n|---|";
    for (size_t i = 0; i < all.results.size(); ++i) o += "---|";
    o += "\n";
    std::vector<std::vector<BudgetChoice>> tables;
    for (const StudyResult& r : all.results) tables.push_back(budget_table(r.rows));
    for (size_t b = 0; b < kStudyBudgets.size(); ++b) {
        o += "| " + fmt("%g", kStudyBudgets[b]) + " |";
        for (size_t i = 0; i < all.results.size(); ++i) o.append(" ").append(cell(all.results[i], tables[i][b])).append(" |");
        o += "\n";
    }
    return o;
}
}  // namespace obscura
