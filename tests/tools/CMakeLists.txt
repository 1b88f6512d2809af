# tests/tools/: the `lsre` command's own subcommands as a user runs them: inspect, bench, monitor.
# lsre inspect FILE.dbc lists what it read (extended multiplexing, a float
# signal) and the file's warnings; a DBC it cannot read exits 1, naming the place.
add_test(NAME lsre.inspect.dbc_lists_messages_signals_and_warnings
  COMMAND ${EXPECT_OUTPUT} 0 "Inner +8.8 +@1 unsigned .* multiplexed multiplexor by Outer 1-1 5-7"
          $<TARGET_FILE:lsre> inspect ${LSRE_TESTS_DIR}/hal/dbc/cantools_constructs.dbc)
set_tests_properties(lsre.inspect.dbc_lists_messages_signals_and_warnings PROPERTIES LABELS tools)
add_test(NAME lsre.inspect.dbc_warns_where_the_file_is_odd
  COMMAND ${EXPECT_OUTPUT} 0 "warning: .*cantools_constructs.dbc:35:6: VAL_ for unknown signal 'NoSuchSignal'"
          $<TARGET_FILE:lsre> inspect ${LSRE_TESTS_DIR}/hal/dbc/cantools_constructs.dbc)
set_tests_properties(lsre.inspect.dbc_warns_where_the_file_is_odd PROPERTIES LABELS tools)
add_test(NAME lsre.inspect.dbc_refuses_a_broken_file_by_place
  COMMAND ${EXPECT_OUTPUT} 1 "float_of_16_bits.dbc:3:14: signal 'A' is 16 bits, but SIG_VALTYPE_ 1"
          $<TARGET_FILE:lsre> inspect ${LSRE_TESTS_DIR}/hal/dbc/float_of_16_bits.dbc)
set_tests_properties(lsre.inspect.dbc_refuses_a_broken_file_by_place PROPERTIES LABELS tools)
add_test(NAME lsre.bench_scheduler.runs_every_tick
  COMMAND ${EXPECT_OUTPUT} 0 "ticks 30, overruns [0-9]+, deadline misses [0-9]+"
          $<TARGET_FILE:lsre> bench scheduler --period-ms 10 --seconds 0.3 --work-ms 0)
set_tests_properties(lsre.bench_scheduler.runs_every_tick PROPERTIES LABELS tools)
add_test(NAME lsre.bench_scheduler.exits_1_on_a_missed_deadline
  COMMAND sh -c "$<TARGET_FILE:lsre> bench scheduler --period-ms 10 --seconds 0.2 --work-ms 15 --fail-on-miss; test $? -eq 1")
set_tests_properties(lsre.bench_scheduler.exits_1_on_a_missed_deadline PROPERTIES LABELS tools)
add_test(NAME lsre.bench_scheduler.refuses_a_budget_above_the_period
  COMMAND ${EXPECT_OUTPUT} 2 "--budget-ms: must not exceed --period-ms"
          $<TARGET_FILE:lsre> bench scheduler --period-ms 10 --budget-ms 20)
set_tests_properties(lsre.bench_scheduler.refuses_a_budget_above_the_period PROPERTIES LABELS tools)
add_test(NAME lsre.bench_scheduler.refuses_a_negative_period
  COMMAND ${EXPECT_OUTPUT} 2 "--period-ms: Value -1 not in range"
          $<TARGET_FILE:lsre> bench scheduler --period-ms -1)
set_tests_properties(lsre.bench_scheduler.refuses_a_negative_period PROPERTIES LABELS tools)
# Each stage's row with its median and p99, and the whole step's.
add_test(NAME lsre.bench_model.prints_the_stage_table
  COMMAND ${EXPECT_OUTPUT} 0 "20 ticks.*\\| lsre cpu \\| encode +\\| +[0-9]+[.][0-9]+ \\| +[0-9]+[.][0-9]+ \\|.*\\| lsre cpu \\| filter +\\| +[0-9.]+ .*\\| lsre cpu \\| rollout +\\| +[0-9.]+ .*\\| lsre cpu \\| whole step +\\| +[0-9]+[.][0-9]+ \\| +[0-9]+[.][0-9]+ \\|"
          $<TARGET_FILE:lsre> bench model --ticks 20 --plans 1 --no-torch)
set_tests_properties(lsre.bench_model.prints_the_stage_table PROPERTIES LABELS tools)

# `lsre inspect` on the committed golden model, and on a file that is not one.
# The checksum printed is the file's own, as sha256sum computes it.
add_test(NAME lsre.inspect.prints_metadata_tensors_and_checksum
  COMMAND sh -c "golden=${LSRE_TESTS_DIR}/models/golden/golden_model.safetensors && sum=$(sha256sum $golden | cut -d' ' -f1) && ${EXPECT_OUTPUT} 0 \"sha256 +$sum .*horizon.*rssm.gru.weight.*tensors, [0-9]+ parameters\" $<TARGET_FILE:lsre> inspect $golden")
set_tests_properties(lsre.inspect.prints_metadata_tensors_and_checksum PROPERTIES LABELS tools)
add_test(NAME lsre.inspect.refuses_a_file_that_is_not_a_model
  COMMAND ${EXPECT_OUTPUT} 1 "README.md: header length [0-9]+ does not fit the file"
          $<TARGET_FILE:lsre> inspect ${PROJECT_SOURCE_DIR}/README.md)
set_tests_properties(lsre.inspect.refuses_a_file_that_is_not_a_model PROPERTIES LABELS tools)

# lsre inspect on the text formats: a summary and exit 0, a broken file exit 1
# naming the line, a bad config exit 2 naming the key (tests/inspect/).
set(INSPECT_FILES ${LSRE_TESTS_DIR}/inspect)
add_test(NAME lsre.inspect.candump_log_lists_its_ids
  COMMAND ${EXPECT_OUTPUT} 0 "4 frames over 0.100 s .*1 extended.* id +100 +2 frames .* id +18DAF110 +1 frames"
          $<TARGET_FILE:lsre> inspect ${INSPECT_FILES}/ego.log)
add_test(NAME lsre.inspect.candump_log_with_garbage_is_broken
  COMMAND ${EXPECT_OUTPUT} 1 "sample.log:4: timestamp 'this' is not .*sample.log: 4 line\\(s\\) are not frames \\(8 are\\)"
          $<TARGET_FILE:lsre> inspect ${LSRE_TESTS_DIR}/hal/candump/sample.log)
add_test(NAME lsre.inspect.lsred_config_summary
  COMMAND ${EXPECT_OUTPUT} 0 "an lsred config .*camera +rear +/dev/video3, 640x480 .*6 ego signals"
          $<TARGET_FILE:lsre> inspect ${PROJECT_SOURCE_DIR}/config/lsred.toml)
add_test(NAME lsre.inspect.vlm_config_summary
  COMMAND ${EXPECT_OUTPUT} 0 "a VLM config for lsre label --config .*server +http://127.0.0.1:8000/v1"
          $<TARGET_FILE:lsre> inspect ${PROJECT_SOURCE_DIR}/config/vlm.toml)
add_test(NAME lsre.inspect.bad_config_exits_2_naming_the_key
  COMMAND ${EXPECT_OUTPUT} 2 "typo.toml:10:13: tick.budjet_ms: unknown key"
          $<TARGET_FILE:lsre> inspect ${INSPECT_FILES}/typo.toml)
add_test(NAME lsre.inspect.labels_whose_time_runs_back_are_broken
  COMMAND ${EXPECT_OUTPUT} 1 "labels.csv:4: t_s 0.100000 must be at least 1 ms after the frame before's \\(0.200000\\)"
          $<TARGET_FILE:lsre> inspect ${INSPECT_FILES}/labels.csv)
set_tests_properties(lsre.inspect.candump_log_lists_its_ids lsre.inspect.candump_log_with_garbage_is_broken
  lsre.inspect.lsred_config_summary lsre.inspect.vlm_config_summary lsre.inspect.bad_config_exits_2_naming_the_key
  lsre.inspect.labels_whose_time_runs_back_are_broken PROPERTIES LABELS tools)

# Each class of hostile file that fuzzing the readers found (tests/inspect/refused/,
# named by what is wrong): lsre inspect refuses it naming the file, the place where
# the format has one, and the problem; exit 1 for a broken file, 2 for a bad config.
set(REFUSED_FILES ${INSPECT_FILES}/refused)
function(lsre_inspect_refuses name file status pattern)
  add_test(NAME lsre.inspect.refuses.${name}
    COMMAND ${EXPECT_OUTPUT} ${status} "${pattern}" $<TARGET_FILE:lsre> inspect ${REFUSED_FILES}/${file})
  set_tests_properties(lsre.inspect.refuses.${name} PROPERTIES LABELS tools)
endfunction()
lsre_inspect_refuses(dbc_message_of_9_bytes message_of_9_bytes.dbc 1
  "message_of_9_bytes.dbc:9:15: message 'Wide': 9 bytes is not a CAN data length")
lsre_inspect_refuses(dbc_minimum_above_maximum minimum_above_maximum.dbc 1
  "minimum_above_maximum.dbc:10:6: signal 'Speed': its minimum 100 is above its maximum 0")
lsre_inspect_refuses(dbc_multiplexor_value_too_large multiplexor_value_too_large.dbc 1
  "multiplexor_value_too_large.dbc:11:12: multiplex value 'm99999999999999999999' is too large")
lsre_inspect_refuses(candump_timestamp_after_2262 timestamp_too_large.log 1
  "timestamp_too_large.log:1: timestamp '\\(9300000000.000000\\)' is after 2262")
lsre_inspect_refuses(candump_fd_frame_of_14_bytes fd_frame_of_14_bytes.log 1
  "fd_frame_of_14_bytes.log:1: CAN FD frame of 14 bytes")
lsre_inspect_refuses(candump_junk_after_a_frame junk_after_a_frame.log 1
  "junk_after_a_frame.log:1: unexpected text after the frame")
lsre_inspect_refuses(candump_only_garbage only_garbage.log 1
  "only_garbage.log:1: timestamp 'this' is not .*only_garbage.log: 2 line\\(s\\) are not frames \\(0 are\\)")
lsre_inspect_refuses(candump_error_frame_of_3_bytes error_frame_of_3_bytes.log 1
  "error_frame_of_3_bytes.log:1: error frame of 3 bytes \\(error frames carry 8\\)")
lsre_inspect_refuses(toml_nul_in_a_string nul_in_a_string.toml 2
  "nul_in_a_string.toml:2:20: .*unescaped control characters")
lsre_inspect_refuses(toml_non_ascii_where_whitespace_belongs toml_whitespace_u00a1.toml 2
  "toml_whitespace_u00a1.toml:2:5: a character outside ASCII outside a string or comment")
lsre_inspect_refuses(vlm_base_url_with_a_space base_url_with_a_space.toml 2
  "base_url_with_a_space.toml:8:12: vlm.base_url: a URL has no spaces or control characters")
lsre_inspect_refuses(vlm_base_url_without_host base_url_without_host.toml 2
  "base_url_without_host.toml:8:12: vlm.base_url: the URL has no host")
lsre_inspect_refuses(safetensors_nul_in_header nul_in_header.safetensors 1
  "nul_in_header.safetensors: header holds a NUL byte at offset 39")
lsre_inspect_refuses(meta_json_nested_too_deep deep_nesting/meta.json 1
  "deep_nesting/meta.json: nested deeper than 32 levels")
lsre_inspect_refuses(meta_json_number_overflow number_overflow/meta.json 1
  "number_overflow/meta.json: not JSON .*number overflow parsing '1e999'")
lsre_inspect_refuses(meta_json_frame_count_that_wraps frame_count_wraps/meta.json 1
  "frame_count_wraps/meta.json: key \"frames\" is out of range \\(9223372036854775808\\)")
lsre_inspect_refuses(meta_json_seed_that_wraps seed_wraps/meta.json 1
  "seed_wraps/meta.json: key \"seed\" is out of range \\(-1\\)")
lsre_inspect_refuses(meta_json_camera_name_a_path camera_name_a_path/meta.json 1
  "camera_name_a_path/meta.json: cameras\\[1\\].name \"../etc\" is not a folder name")
lsre_inspect_refuses(meta_json_camera_name_repeated camera_name_repeated/meta.json 1
  "camera_name_repeated/meta.json: cameras\\[1\\].name \"front\" is given twice")
lsre_inspect_refuses(splits_json_misspelt_key misspelt_key/splits.json 1
  "misspelt_key/splits.json: unknown key \"by_categroy\"")
lsre_inspect_refuses(splits_json_number_overflow clip_name_a_number/splits.json 1
  "clip_name_a_number/splits.json: not JSON .*number overflow")
lsre_inspect_refuses(splits_json_clip_in_no_split clip_in_no_split/splits.json 1
  "clip_in_no_split/splits.json: clip \"school_bus_indist_0000\" is in no split")
# A 2 GiB config (sparse: no disk) is refused by its size, before it is read.
add_test(NAME lsre.inspect.refuses.config_larger_than_1_mib
  COMMAND sh -c "truncate -s 2G huge.toml && ${EXPECT_OUTPUT} 2 'huge.toml: 2147483648 bytes; a config file is at most 1048576 bytes' $<TARGET_FILE:lsre> inspect huge.toml; status=$?; rm -f huge.toml; exit $status")
set_tests_properties(lsre.inspect.refuses.config_larger_than_1_mib PROPERTIES LABELS tools)
# lsre monitor --can names the interface and the call when it cannot listen.
add_test(NAME lsre.monitor.can_refuses_an_interface_it_cannot_open
  COMMAND ${EXPECT_OUTPUT} 1 "lsre monitor: no_such_can9: .*failed: "
          $<TARGET_FILE:lsre> monitor --can no_such_can9 --seconds 1)
set_tests_properties(lsre.monitor.can_refuses_an_interface_it_cannot_open PROPERTIES LABELS tools)
