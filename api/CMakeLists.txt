utcell_module(utcell_api DIR api
              DEPS utcell_storage nlohmann_json::nlohmann_json
                   prometheus-cpp::core)
