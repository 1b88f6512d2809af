// The paper's figures (see paper_figures.hpp), in percent and milliseconds as printed there.
#include "paper_figures.hpp"

namespace lsre::eval {

nlohmann::json paper_figures() {
  return {
      {"frame_detection",
       {{"emergency_vehicle/indist/Always-Safe", {54.36, 0.00}},
        {"emergency_vehicle/fewshot/Always-Safe", {66.64, 0.00}},
        {"emergency_vehicle/indist/VLM-Only", {91.80, 84.07}},
        {"emergency_vehicle/fewshot/VLM-Only", {93.38, 98.53}},
        {"emergency_vehicle/indist/LSRE", {85.66, 98.64}},
        {"emergency_vehicle/fewshot/LSRE", {91.29, 92.06}},
        {"construction_zone/indist/Always-Safe", {33.49, 0.00}},
        {"construction_zone/fewshot/Always-Safe", {42.03, 0.00}},
        {"construction_zone/indist/VLM-Only", {93.49, 90.36}},
        {"construction_zone/fewshot/VLM-Only", {79.40, 74.36}},
        {"construction_zone/indist/LSRE", {89.54, 91.61}},
        {"construction_zone/fewshot/LSRE", {72.57, 76.90}},
        {"school_bus/indist/Always-Safe", {27.60, 0.00}},
        {"school_bus/fewshot/Always-Safe", {59.79, 0.00}},
        {"school_bus/indist/VLM-Only", {97.14, 96.71}},
        {"school_bus/fewshot/VLM-Only", {81.69, 96.24}},
        {"school_bus/indist/LSRE", {93.32, 93.08}},
        {"school_bus/fewshot/LSRE", {79.88, 93.14}},
        {"overall/indist/Always-Safe", {38.48, 0.00}},
        {"overall/fewshot/Always-Safe", {56.15, 0.00}},
        {"overall/indist/VLM-Only", {94.14, 90.38}},
        {"overall/fewshot/VLM-Only", {84.82, 89.71}},
        {"overall/indist/LSRE", {89.51, 94.44}},
        {"overall/fewshot/LSRE", {81.25, 87.37}}}},
      // [event recall %, mean lead ms]
      {"event_warning",
       {{"Heuristic/emergency_vehicle", {100.0, 0.0}},
        {"Heuristic/construction_zone", {100.0, 0.0}},
        {"Heuristic/school_bus", {100.0, 0.0}},
        {"Heuristic/overall", {100.0, 0.0}},
        {"VLM-Only/emergency_vehicle", {97.0, 51.5}},
        {"VLM-Only/construction_zone", {100.0, 248.0}},
        {"VLM-Only/school_bus", {100.0, 454.5}},
        {"VLM-Only/overall", {99.0, 51.7}},
        {"LSRE/emergency_vehicle", {99.5, 1480.0}},
        {"LSRE/construction_zone", {100.0, 3273.5}},
        {"LSRE/school_bus", {100.0, 2792.5}},
        {"LSRE/overall", {99.8, 2515.3}}}},
      {"false_alarms", {{"LSRE w/o filter", 8.29}, {"LSRE", 0.98}}},
      // [median ms, p95 ms]
      {"latency", {{"VLM-Only", {2917.0, 3706.0}}, {"LSRE", {9.44, 11.91}}}},
  };
}

}  // namespace lsre::eval
