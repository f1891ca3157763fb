"""Bad input: every invalid input gives a one-line error naming the parameter (and the allowed range or values
where there is one), a non-zero exit and no traceback.  `python -m tests.bad_input_table` prints this list
with the messages (the table in verification/RESULTS.md)."""
import json
import zipfile

import numpy as np
import pytest

from refsph.cli import main

SET = ["run", "sessile", "--set"]

# (id, argv ({tmp} = a folder holding FILES and CHECKPOINTS), texts the error message must contain)
CASES = [
    # scene fields via --set: out of range, wrong type, unknown
    ("nx negative", SET + ["nx=-1"], ["nx = -1", "allowed range [8, 4000]"]),
    ("nx too small", SET + ["nx=5"], ["nx = 5", "allowed range [8, 4000]"]),
    ("nx too large", SET + ["nx=4001"], ["nx = 4001", "allowed range [8, 4000]"]),
    ("nx not an integer", SET + ["nx=1e3"], ["nx = '1e3'", "must be an integer", "[8, 4000]"]),
    ("nx not a number", SET + ["nx=abc"], ["nx = 'abc'", "must be an integer"]),
    ("rho_g zero", SET + ["rho_g=0"], ["rho_g = 0.0", "allowed range (0.0, inf] kg/m^3"]),
    ("rho_l negative", SET + ["rho_l=-1000"], ["rho_l = -1000.0", "allowed range (0.0, inf]"]),
    ("sigma negative", SET + ["sigma=-0.1"], ["sigma = -0.1", "allowed range [0.0, inf] N/m"]),
    ("sigma not a number", SET + ["sigma=strong"], ["sigma = 'strong'", "must be a number"]),
    ("theta_eq 0", SET + ["theta_eq_deg=0"], ["theta_eq_deg = 0.0", "allowed range (0.0, 180.0) deg"]),
    ("theta_eq 180", SET + ["theta_eq_deg=180"], ["theta_eq_deg = 180.0", "(0.0, 180.0)"]),
    ("theta_eq negative", SET + ["theta_eq_deg=-30"], ["theta_eq_deg = -30.0", "(0.0, 180.0)"]),
    ("theta_eq nan", SET + ["theta_eq_deg=nan"], ["theta_eq_deg = nan", "must be finite", "(0.0, 180.0)"]),
    ("theta_eq + delta > 180", SET + ["theta_eq_deg=170", "--set", "contact.delta_theta_deg=20"],
     ["contact.delta_theta_deg", "190", "(0, 180)"]),
    ("delta_theta out of range", SET + ["contact.delta_theta_deg=45"],
     ["contact.delta_theta_deg = 45.0", "[-30.0, 30.0]"]),
    ("integral without the measured-angle force", SET + ["contact.adjust=eq21", "--set",
                                                         "contact.adjust.integral_time=0.005"],
     ["contact.adjust.integral_time", "(eq21) has: radius, delta"]),
    ("integral deadband not below its window", SET + ["contact.adjust.integral_deadband=5", "--set",
                                                      "contact.adjust.integral_window=5"],
     ["contact.adjust.integral_deadband = 5.0", "below integral_window = 5.0"]),
    ("arc sensor without the measured-angle force", SET + ["contact.adjust=eq21", "--set", "contact.adjust.sensor=arc"],
     ["contact.adjust.sensor", "(eq21) has: radius, delta"]),
    ("arc sensor's curvature band inside the angle band",
     SET + ["contact.adjust.sensor=arc", "--set", "contact.adjust.curvature_band=6"],
     ["contact.adjust.curvature_band = 6.0", "band + 4.5 = 6.0"]),
    ("sensor unknown", SET + ["contact.adjust.sensor=circle"], ["contact.adjust.sensor", "'fit', 'arc'"]),
    ("integral time negative", SET + ["contact.adjust.integral_time=-1"],
     ["contact.adjust.integral_time = -1.0", "[0.0, 10.0] s"]),
    ("gravity inf", SET + ["gravity=inf"], ["gravity = inf", "must be finite", "[0.0, inf]"]),
    ("cfl_c zero", SET + ["numerics.cfl_c=0"], ["numerics.cfl_c = 0.0", "allowed range (0.0, 2.0]"]),
    ("cfl_mu too large", SET + ["numerics.cfl_mu=3"], ["numerics.cfl_mu = 3.0", "allowed range (0.0, 1.0]"]),
    ("c_l zero", SET + ["numerics.c_l=0"], ["numerics.c_l = 0.0", "(0.0, inf] m/s"]),
    ("gamma_l below 1", SET + ["numerics.gamma_l=0.5"], ["numerics.gamma_l = 0.5", "[1.0, inf]"]),
    ("background pressure negative", SET + ["numerics.background_pressure=-0.1"],
     ["numerics.background_pressure = -0.1", "[0.0, 5.0] B_l"]),
    ("h_factor too large", SET + ["numerics.h_factor=3"], ["numerics.h_factor = 3.0", "[0.5, 2.0] dx"]),
    ("skin negative", SET + ["numerics.skin=-0.1"], ["numerics.skin = -0.1", "[0.0, 3.0] h"]),
    ("perturbation too large", SET + ["perturbation=0.5"], ["perturbation = 0.5", "[0.0, 0.3] dx"]),
    ("seed negative", SET + ["seed=-1"], ["seed = -1", "[0, inf]"]),
    ("wall layers too few", SET + ["wall.layers=2"], ["wall.layers = 2", "[3, 8]"]),
    ("wall layers short of 3h", SET + ["wall.layers=4"], ["wall.layers = 4", "3h = 4.5 dx", "[5, 8]"]),
    ("dt_floor above 1", SET + ["dt_floor=2"], ["dt_floor = 2.0", "[0.0, 1.0] dt_0"]),
    ("check_every negative", SET + ["check_every=-1"], ["check_every = -1", "[0, inf]"]),
    ("max_steps negative", SET + ["max_steps=-5"], ["max_steps = -5", "[0, inf]"]),
    ("t_end zero", SET + ["t_end=0"], ["t_end = 0.0", "(0.0, inf] s"]),
    ("integrator unknown", SET + ["numerics.integrator=rk4"], ["numerics.integrator = 'rk4'", "'kdk', 'pc'"]),
    ("boundary unknown", SET + ["boundary=open"], ["boundary = 'open'", "'periodic', 'box'"]),
    ("curvature scheme unknown", SET + ["numerics.curvature=exact"],
     ["numerics.curvature = 'exact'", "'printed', 'renormalised'"]),
    ("kind unknown", SET + ["kind=square"], ["kind = 'square'", "'square-drop', 'sessile'"]),
    ("bool not a bool", SET + ["numerics.interface_curvature=maybe"],
     ["numerics.interface_curvature = 'maybe'", "true or false"]),
    ("unknown field", SET + ["bogus=1"], ["unknown scene field 'bogus'", "case fields", "numerics.h_factor"]),
    ("unknown method field", SET + ["numerics.bogus=1"], ["unknown method field 'numerics.bogus'", "h_factor"]),
    ("unknown wall model", SET + ["wall=nosuch"], ["wall = 'nosuch'", "'summation', 'adami'"]),
    ("unknown adjusting force", SET + ["contact.adjust=nosuch"],
     ["contact.adjust = 'nosuch'", "'eq21', 'measured-angle', 'none'"]),
    ("unknown preset", ["run", "sessile", "--preset", "nosuch"], ["preset = 'nosuch'", "'paper', 'refsph'"]),
    ("contact field without a contact model", ["run", "square-drop", "--set", "contact.anchor=p"],
     ["contact.anchor", "no contact model"]),
    ("--set without =", SET + ["sigma"], ["--set 'sigma'", "FIELD=VALUE"]),
    ("resolution malformed", SET + ["resolution=100by50"], ["resolution = '100by50'", "NXxNY"]),
    ("resolution not the paper's NX x NX/2", SET + ["resolution=100x40"], ["resolution = '100x40'", "100x50"]),
    ("resolution spacing not dividing the box", SET + ["box_x=7.35e-3", "--set", "resolution=100x50"],
     ["resolution = '100x50'", "does not divide the box", "set nx"]),
    ("rest drop against the side walls", ["run", "fig9", "--set", "theta_eq_deg=30"],
     ["box_x = 0.006", "6.42 mm wide", "box_x >= 0.007615"]),
    ("resolution zero", SET + ["resolution=0x0"], ["resolution = '0x0'", ">= 1"]),
    # impossible geometry
    ("lump wider than the box", SET + ["lump_x=0.02"], ["lump_x = 0.02", "outside the box [0, 0.01]"]),
    ("lump taller than the box", SET + ["lump_y=6e-3"], ["lump_y = 0.006", "box_y"]),
    ("lump smaller than 3h", SET + ["lump_x=1e-5"], ["lump_x = 1e-05", "3h", "allowed range"]),
    ("lump off the box", SET + ["lump_offset_x=0.01"], ["lump_offset_x = 0.01", "outside the box"]),
    ("box_y not a multiple of dx", SET + ["box_y=5.05e-3"], ["box_y = 0.00505", "whole number of dx"]),
    ("box_x zero", SET + ["box_x=0"], ["box_x = 0.0", "(0.0, inf] m"]),
    ("sessile in a periodic box", SET + ["boundary=periodic"], ["boundary = 'periodic'", "'box'"]),
    # command-line options
    ("--t-end zero", ["run", "sessile", "--t-end", "0"], ["--t-end 0.0", "> 0 s"]),
    ("--t-end negative", ["run", "sessile", "--t-end", "-1"], ["--t-end -1.0", "> 0 s"]),
    ("--t-end inf", ["run", "sessile", "--t-end", "inf"], ["--t-end inf", "finite"]),
    ("--t-end not a number", ["run", "sessile", "--t-end", "abc"], ["--t-end", "invalid float value: 'abc'"]),
    ("--steps zero", ["run", "sessile", "--steps", "0"], ["--steps 0", ">= 1"]),
    ("--steps not an integer", ["run", "sessile", "--steps", "1.5"], ["--steps", "invalid int value: '1.5'"]),
    ("--t-end with --steps", ["run", "sessile", "--t-end", "0.01", "--steps", "5"], ["--steps", "not allowed with",
                                                                                      "--t-end"]),
    ("--log-every zero", ["run", "sessile", "--log-every", "0"], ["--log-every 0", ">= 1"]),
    ("--checkpoint-every negative", ["run", "sessile", "--checkpoint-every", "-1"], ["--checkpoint-every -1", ">= 0"]),
    ("unknown option", ["run", "sessile", "--bogus-option"], ["unrecognized arguments: --bogus-option"]),
    ("unknown command", ["frobnicate"], ["invalid choice: 'frobnicate'", "'run', 'scenes'"]),
    ("no command", [], ["cmd"]),
    ("unknown scene", ["run", "nosuchscene"], ["unknown scene 'nosuchscene'", "square-drop, sessile"]),
    ("--out is a file", ["run", "sessile", "--out", "{tmp}/a_file"], ["--out", "a_file", "not a directory"]),
    # scene TOML files
    ("TOML missing", ["run", "{tmp}/missing.toml"], ["missing.toml", "cannot be read", "No such file"]),
    ("TOML is a directory", ["run", "{tmp}/folder.toml"], ["folder.toml", "cannot be read"]),
    ("TOML syntax error", ["run", "{tmp}/syntax.toml"], ["syntax.toml", "not valid TOML"]),
    ("TOML not UTF-8", ["run", "{tmp}/binary.toml"], ["binary.toml", "not UTF-8"]),
    ("TOML unknown key", ["run", "{tmp}/unknown.toml"], ["unknown.toml", "unknown field(s) 'bogus_key'"]),
    ("TOML table", ["run", "{tmp}/table.toml"], ["table.toml", "unknown field(s) 'fluids'"]),
    ("TOML string for an integer", ["run", "{tmp}/nx_string.toml"], ["nx = 'fifty'", "must be an integer", "[8, 4000]"]),
    ("TOML float for an integer", ["run", "{tmp}/nx_float.toml"], ["nx = 50.5", "must be an integer"]),
    ("TOML string for a number", ["run", "{tmp}/sigma_string.toml"], ["sigma = '0.07'", "must be a number"]),
    ("TOML integer for a bool", ["run", "{tmp}/bool_int.toml"], ["stop_at_rest = 1", "true or false"]),
    ("TOML integer for a method bool", ["run", "{tmp}/method_bool_int.toml"],
     ["numerics.interface_curvature = 1", "true or false"]),
    ("TOML nan", ["run", "{tmp}/theta_nan.toml"], ["theta_eq_deg = nan", "must be finite"]),
    ("TOML theta_eq out of range", ["run", "{tmp}/theta_200.toml"], ["theta_eq_deg = 200.0", "(0.0, 180.0)"]),
    ("TOML unknown base", ["run", "{tmp}/base_unknown.toml"], ["base = 'nosuch'", "'square-drop', 'sessile'"]),
    ("TOML base not a string", ["run", "{tmp}/base_int.toml"], ["base = 5", "'square-drop', 'sessile'"]),
    # checkpoints (--resume)
    ("checkpoint missing", ["run", "--resume", "{tmp}/missing.npz"], ["checkpoint", "missing.npz", "no such file"]),
    ("checkpoint is a directory", ["run", "--resume", "{tmp}"], ["checkpoint", "is a directory"]),
    ("checkpoint empty", ["run", "--resume", "{tmp}/empty.npz"], ["empty.npz", "not a refsph checkpoint", "empty"]),
    ("checkpoint text", ["run", "--resume", "{tmp}/text.npz"], ["text.npz", "not a refsph checkpoint"]),
    ("checkpoint truncated", ["run", "--resume", "{tmp}/truncated.npz"], ["truncated.npz", "not a refsph checkpoint"]),
    ("checkpoint bit flip", ["run", "--resume", "{tmp}/flipped.npz"], ["flipped.npz", "corrupt"]),
    ("state.npz as checkpoint", ["run", "--resume", "{tmp}/state.npz"], ["state.npz", "not a refsph checkpoint"]),
    ("checkpoint foreign format", ["run", "--resume", "{tmp}/foreign.npz"], ["foreign.npz", "format 'other'"]),
    ("checkpoint newer version", ["run", "--resume", "{tmp}/version.npz"], ["version.npz", "format version 99",
                                                                            "reads version 1"]),
    ("checkpoint wrong shape", ["run", "--resume", "{tmp}/shape.npz"], ["shape.npz", "array 'x' has shape"]),
    ("checkpoint non-finite", ["run", "--resume", "{tmp}/nan.npz"], ["nan.npz", "array 'u' is not finite"]),
    ("checkpoint ids not a permutation", ["run", "--resume", "{tmp}/ids.npz"], ["ids.npz", "'ids' is not a permutation"]),
    ("checkpoint invalid scene", ["run", "--resume", "{tmp}/scene.npz"], ["scene.npz", "scene is not valid",
                                                                        "nx = 3"]),
    ("checkpoint and a scene", ["run", "sessile", "--resume", "{tmp}/good.npz"], ["--resume", "no SCENE"]),
    ("checkpoint of custom particles", ["run", "--resume", "{tmp}/custom.npz"], ["custom.npz", "not the particles"]),
    # port conformance kit (golden data)
    ("golden dir missing", ["compare", "{tmp}/no_golden", "{tmp}"], ["golden directory", "no_golden", "no manifest"]),
    ("golden manifest not JSON", ["compare", "{tmp}/golden_garbage", "{tmp}"], ["manifest.json", "not valid JSON"]),
    ("golden manifest foreign", ["compare", "{tmp}/golden_foreign", "{tmp}"], ["manifest.json",
                                                                             "not a refsph golden manifest"]),
    ("golden unknown case", ["golden", "{tmp}/g", "--case", "nosuch"], ["--case 'nosuch'", "allowed:"]),
    ("golden output is a file", ["golden", "{tmp}/a_file"], ["a_file", "cannot write golden data"]),
    ("compare without arguments", ["compare"], ["golden_dir, port_dir"]),
    # recordings (refsph check / refsph replay)
    ("recording missing (check)", ["check", "{tmp}/nope.rrd"], ["nope.rrd", "no such file"]),
    ("recording missing (replay)", ["replay", "{tmp}/nope.rrd"], ["nope.rrd", "no such file"]),
    ("recording not rerun data (check)", ["check", "{tmp}/junk.rrd"], ["junk.rrd", "not a readable rerun recording"]),
    ("recording not rerun data (replay)", ["replay", "{tmp}/junk.rrd"], ["junk.rrd", "not a readable rerun recording"]),
    ("recording empty", ["check", "{tmp}/empty.rrd"], ["empty.rrd", "not a readable rerun recording"]),
    ("recording is a directory", ["check", "{tmp}/dir.rrd"], ["dir.rrd", "not a file"]),
    ("check tolerance negative", ["check", "{tmp}/junk.rrd", "--tol", "-1"], ["--tol", "finite number >= 0"]),
    ("check tolerance nan", ["check", "{tmp}/junk.rrd", "--tol", "nan"], ["--tol nan", "finite number >= 0"]),
    ("replay port out of range", ["replay", "{tmp}/junk.rrd", "--web-port", "0"], ["--web-port 0", "[1, 65535]"]),
    # --- output location (checked before any work) ---
    ("--out holds a folder named state.npz", ["run", "sessile", "--out", "{tmp}/clash_state"],
     ["clash_state", "state.npz is a directory"]),
    ("--out holds a folder named summary.json", ["run", "sessile", "--out", "{tmp}/clash_summary"],
     ["summary.json is a directory"]),
    ("--out holds a folder named checkpoint.npz", ["run", "sessile", "--out", "{tmp}/clash_ckpt"],
     ["checkpoint.npz is a directory"]),
    ("--out holds a folder named run.rrd", ["run", "sessile", "--out", "{tmp}/clash_rrd"], ["run.rrd is a directory"]),
    ("--out folder name too long", ["run", "sessile", "--out", "{tmp}/" + "d" * 300], ["--out", "300 bytes",
                                                                                     "limit of 255"]),
    ("--out path too long", ["run", "sessile", "--out", "{tmp}/" + "/".join(["e" * 200] * 25)],
     ["--out", "output paths are", "limit of"]),
    ("--out not UTF-8", ["run", "sessile", "--out", "{tmp}/bad\udcff"], ["--out", "not valid UTF-8"]),
    ("--out inside a file", ["run", "sessile", "--out", "{tmp}/a_file/sub"], ["--out", "a_file", "not a directory"]),
    ("--out on a file system without free space (/proc)", ["run", "sessile", "--out", "/proc/refsph-out", "--no-record"],
     ["--out '/proc/refsph-out'", "MB free"]),
    ("--out in use by a running run", ["run", "sessile", "--out", "{tmp}/busy"],
     ["--out", "busy", "in use by another refsph run (pid"]),
    # --- scene names (the output folder) ---
    ("name absolute path", SET + ["name=/some/abs/path"], ["name = '/some/abs/path'", "'/' not allowed", "A-Z a-z"]),
    ("name ..", SET + ["name=.."], ["name = '..'", "not a folder name"]),
    ("name .", SET + ["name=."], ["name = '.'", "not a folder name"]),
    ("name empty", SET + ["name="], ["name = ''", "empty", "1 to 100 characters"]),
    ("name with a NUL", SET + ["name=a\x00b"], ["name = 'a\\x00b'", "NUL"]),
    ("name relative path", SET + ["name=../up"], ["name = '../up'", "'/' not allowed"]),
    ("name with a space", SET + ["name=my run"], ["name = 'my run'", "' ' not allowed"]),
    ("name with a control character", SET + ["name=a\x01b"], ["name = 'a\\x01b'", "not allowed"]),
    ("name too long", SET + ["name=" + "n" * 101], ["101 characters", "1 to 100 characters"]),
    ("name in TOML", ["run", "{tmp}/name_path.toml"], ["name = '../../x'", "not allowed"]),
    # --- extreme values and scale ---
    ("c_l 1e200", SET + ["numerics.c_l=1e200"], ["numerics.c_l", "c_l^2 = inf", "finite positive"]),
    ("rho_l 1e308", SET + ["rho_l=1e308"], ["rho_l", "= inf", "finite positive"]),
    ("rho_g 1e-320", SET + ["rho_g=1e-320"], ["rho_g", "finite positive"]),
    ("sigma 1e300", SET + ["sigma=1e300"], ["sigma = 1e+300", "capillary pressure", "allowed range [0, "]),
    ("sigma above the stiffness", SET + ["sigma=100"], ["sigma = 100.0", "exceeds the liquid stiffness"]),
    ("gravity 1e300", SET + ["gravity=1e300"], ["gravity = 1e+300", "hydrostatic pressure", "allowed range [0, "]),
    ("gravity above the stiffness", SET + ["gravity=1e4"], ["gravity = 10000.0", "exceeds the liquid stiffness"]),
    ("box 1e-200 m", SET + ["box_x=1e-200", "--set", "box_y=5e-201", "--set", "lump_x=2.6e-201", "--set",
                            "lump_y=1.3e-201"], ["box_x, nx", "dx^2 = 0", "finite positive"]),
    ("box 1e300 m", SET + ["box_x=1e300", "--set", "box_y=5e299", "--set", "lump_x=2.6e299", "--set",
                           "lump_y=1.3e299"], ["box_x, nx", "dx^2 = inf"]),
    ("box_y 1000 m (particle count)", SET + ["box_y=1000"], ["nx = 50", "box_y = 1000.0 m", "particles",
                                                              "limit is 2e+06"]),
    ("nx 4000 in a square box (particle count)", SET + ["nx=4000", "--set", "box_y=0.01"], ["nx = 4000",
                                                                                             "limit is 2e+06"]),
    ("lump fills the box", SET + ["lump_x=0.01", "--set", "lump_y=5e-3"], ["lump_x x lump_y", "need both phases"]),
    ("cfl_c tiny with c_l huge", SET + ["numerics.c_l=1e150", "--set", "numerics.cfl_c=1e-160"],
     ["numerics.c_l", "finite positive"]),
    # --- input files ---
    ("TOML nested 20000 deep", ["run", "{tmp}/deep.toml"], ["deep.toml", "nested too deep"]),
    ("TOML above 1 MB", ["run", "{tmp}/huge.toml"], ["huge.toml", "above the limit of 1000000 bytes"]),
    ("TOML is /dev/zero", ["run", "{tmp}/zero.toml"], ["zero.toml", "not a regular file"]),
    ("TOML is a FIFO", ["run", "{tmp}/fifo.toml"], ["fifo.toml", "not a regular file"]),
    ("checkpoint is /dev/zero", ["run", "--resume", "/dev/zero"], ["'/dev/zero'", "not a regular file"]),
    ("checkpoint is a FIFO", ["run", "--resume", "{tmp}/fifo.npz"], ["fifo.npz", "not a regular file"]),
    # --- checkpoint metadata ---
    ("checkpoint nf a string", ["run", "--resume", "{tmp}/meta_nf.npz"], ["meta_nf.npz", "'nf' = '576'",
                                                                          "integer >= 1"]),
    ("checkpoint nf negative", ["run", "--resume", "{tmp}/meta_nf_neg.npz"], ["'nf' = -5", "integer >= 1"]),
    ("checkpoint nw a float", ["run", "--resume", "{tmp}/meta_nw.npz"], ["'nw' = 0.5", "integer >= 0"]),
    ("checkpoint step a float", ["run", "--resume", "{tmp}/meta_step.npz"], ["'step' = 1.5", "integer >= 0"]),
    ("checkpoint step a bool", ["run", "--resume", "{tmp}/meta_step_bool.npz"], ["'step' = True", "integer"]),
    ("checkpoint evaluations null", ["run", "--resume", "{tmp}/meta_eval.npz"], ["'evaluations' = None"]),
    ("checkpoint resort_pending a string", ["run", "--resume", "{tmp}/meta_resort.npz"],
     ["'resort_pending' = 'yes'", "true or false"]),
    ("checkpoint scene a list", ["run", "--resume", "{tmp}/meta_scene.npz"], ["'scene' = [1, 2]", "table"]),
    ("checkpoint run a list", ["run", "--resume", "{tmp}/meta_run.npz"], ["'run' = [1]", "must be a table"]),
    ("checkpoint run.t_end negative", ["run", "--resume", "{tmp}/meta_t_end.npz"], ["'run.t_end' = -1.0",
                                                                                    "> 0 s or null"]),
    ("checkpoint run.max_steps a string", ["run", "--resume", "{tmp}/meta_max_steps.npz"],
     ["'run.max_steps' = '10'", "integer >= 1"]),
    ("checkpoint run counts wrong", ["run", "--resume", "{tmp}/meta_counts.npz"], ["'run.limiting_dt_counts'"]),
    ("checkpoint last_criterion a number", ["run", "--resume", "{tmp}/meta_crit.npz"], ["'last_criterion' = 5"]),
    ("checkpoint dt0 negative", ["run", "--resume", "{tmp}/dt0_neg.npz"], ["array 'dt0'", "= -1e-05",
                                                                          "finite time step > 0 s"]),
    ("checkpoint dt0 NaN after step 0", ["run", "--resume", "{tmp}/dt0_nan.npz"], ["array 'dt0'", "is NaN"]),
    ("checkpoint dt0 a string", ["run", "--resume", "{tmp}/dt0_str.npz"], ["array 'dt0'", "float64"]),
    ("checkpoint last_dt zero", ["run", "--resume", "{tmp}/last_dt_zero.npz"], ["array 'last_dt'", "> 0 s"]),
    ("checkpoint time negative", ["run", "--resume", "{tmp}/time_neg.npz"], ["array 'time'", ">= 0 s"]),
    ("checkpoint phase float", ["run", "--resume", "{tmp}/phase_float.npz"], ["array 'phase'", "integer type"]),
    ("checkpoint wall_colour float", ["run", "--resume", "{tmp}/wall_float.npz"], ["array 'wall_colour'",
                                                                                   "integer type"]),
    ("checkpoint contact arrays incomplete", ["run", "--resume", "{tmp}/contact_part.npz"],
     ["array 'contact_", "is missing"]),
    ("checkpoint contact arrays of unequal length", ["run", "--resume", "{tmp}/contact_len.npz"],
     ["array 'contact_drop'", "expected (2,) integers"]),
    ("checkpoint contact index out of range", ["run", "--resume", "{tmp}/contact_idx.npz"],
     ["array 'contact_l'", "indices outside"]),
    ("checkpoint young_integral 2-D", ["run", "--resume", "{tmp}/young_2d.npz"], ["array 'young_integral'",
                                                                               "1-D finite float"]),
    ("checkpoint scene out of scale", ["run", "--resume", "{tmp}/scene_scale.npz"], ["scene is not valid",
                                                                                    "limit is 2e+06"]),
    # --- resume ends ---
    ("--resume --steps before the checkpoint", ["run", "--resume", "{tmp}/good.npz", "--steps", "1", "--out",
                                                "{tmp}/resume_out"], ["--steps 1", "checkpoint is at step 1"]),
    ("--resume --t-end before the checkpoint", ["run", "--resume", "{tmp}/good.npz", "--t-end", "1e-9", "--out",
                                                "{tmp}/resume_out"], ["--t-end 1e-09 s", "checkpoint is at t ="]),
    # --- options ---
    ("--log-every huge", ["run", "sessile", "--log-every", "100000000000000000000"], ["--log-every", "[1, 2147483647]"]),
    ("--steps huge", ["run", "sessile", "--steps", "100000000000000000000"], ["--steps", "[1, 2147483647]"]),
    ("--checkpoint-every huge", ["run", "sessile", "--checkpoint-every", "10000000000000"],
     ["--checkpoint-every", "[0, 2147483647]"]),
    ("resolution and nx both", SET + ["resolution=100x50", "--set", "nx=60"], ["resolution", "nx", "give one"]),
    ("replay ports equal", ["replay", "{tmp}/junk.rrd", "--web-port", "9000", "--grpc-port", "9000"],
     ["--web-port 9000 and --grpc-port 9000", "must differ"]),
    # --- golden manifests ---
    ("golden manifest a list", ["compare", "{tmp}/golden_list", "{tmp}"], ["manifest.json", "a JSON list"]),
    ("golden manifest without cases", ["compare", "{tmp}/golden_nocases", "{tmp}"], ["manifest.json", "'cases'"]),
    ("golden manifest not UTF-8", ["compare", "{tmp}/golden_binary", "{tmp}"], ["manifest.json", "not UTF-8"]),
    ("golden manifest case without files", ["compare", "{tmp}/golden_nofiles", "{tmp}"],
     ["cases.c.files", "missing"]),
    ("golden manifest stage_order a string", ["compare", "{tmp}/golden_order", "{tmp}"], ["'stage_order'"]),
    ("golden manifest n_fluid a string", ["compare", "{tmp}/golden_nfluid", "{tmp}"], ["cases.c.n_fluid"]),
]

TOML_FILES = {
    "syntax.toml": b"nx = [50\n", "binary.toml": b"\xff\xfe\x00\x01", "unknown.toml": b"bogus_key = 1\n",
    "table.toml": b"[fluids]\nrho_l = 1000\n", "nx_string.toml": b'nx = "fifty"\n', "nx_float.toml": b"nx = 50.5\n",
    "sigma_string.toml": b'sigma = "0.07"\n', "bool_int.toml": b"stop_at_rest = 1\n",
    "method_bool_int.toml": b"[method.numerics]\ninterface_curvature = 1\n",
    "theta_nan.toml": b"theta_eq_deg = nan\n", "theta_200.toml": b'base = "sessile"\ntheta_eq_deg = 200\n',
    "base_unknown.toml": b'base = "nosuch"\n', "base_int.toml": b"base = 5\n", "a_file": b"",
    "empty.npz": b"", "text.npz": b"not a checkpoint\n",
    "golden_garbage/manifest.json": b"garbage{", "golden_foreign/manifest.json": b'{"cases": 5}',
    "junk.rrd": b"not a recording" * 10, "empty.rrd": b"",
    "name_path.toml": b'name = "../../x"\n',
    "deep.toml": b"a = " + b"[" * 20000 + b"\n", "huge.toml": b"# padding\n" * 110_000,
    "golden_list/manifest.json": b"[1, 2]",
    "golden_nocases/manifest.json": b'{"format": "refsph-golden", "stage_order": [], "stages": {}}',
    "golden_binary/manifest.json": b"\xff\xfe{}",
    "golden_nofiles/manifest.json": b'{"format": "refsph-golden", "stage_order": ["s"], "stages": {"s": {"arrays": '
                                    b'{}}}, "cases": {"c": {"n_fluid": 1, "n_dummy": 0, "stages": ["s"]}}}',
    "golden_order/manifest.json": b'{"format": "refsph-golden", "stage_order": "s", "stages": {}, "cases": {}}',
    "golden_nfluid/manifest.json": b'{"format": "refsph-golden", "stage_order": [], "stages": {}, "cases": {"c": '
                                   b'{"n_fluid": "1", "n_dummy": 0, "stages": [], "files": {}}}}',
}
CLASH = {"clash_state": "state.npz", "clash_summary": "summary.json", "clash_ckpt": "checkpoint.npz",
         "clash_rrd": "run.rrd"}


def _rewrite(src, dst, arrays=None, meta=None):
    """Copy checkpoint `src` to `dst` with some arrays or meta entries replaced."""
    with np.load(src) as z:
        d = {k: z[k] for k in z.files}
    m = json.loads(str(d["meta"]))
    m.update(meta or {})
    d.update(arrays or {})
    d["meta"] = np.array(json.dumps(m))
    with open(dst, "wb") as f:
        np.savez(f, **d)


def make_bad_files(tmp):
    """Write the bad TOML files and the broken checkpoints of CASES into the folder `tmp`."""
    from refsph.checkpoint import save_checkpoint
    from refsph.scenes import builtin_scene
    from refsph.simulation import Simulation
    for name, data in TOML_FILES.items():
        (tmp / name).parent.mkdir(exist_ok=True)
        (tmp / name).write_bytes(data)
    (tmp / "folder.toml").mkdir()
    (tmp / "dir.rrd").mkdir()
    for d, n in CLASH.items():
        (tmp / d / n).mkdir(parents=True)
    import os
    (tmp / "zero.toml").symlink_to("/dev/zero")
    os.mkfifo(tmp / "fifo.toml")
    os.mkfifo(tmp / "fifo.npz")
    from refsph.preflight import LOCK_NAME
    (tmp / "busy").mkdir()                                  # held by a live process: this one
    (tmp / "busy" / LOCK_NAME).write_text(f"{os.getpid()}\n")
    sim = Simulation(builtin_scene("square-drop").replace(nx=24, box_x=2.4e-3, box_y=2.4e-3, lump_x=1.2e-3,
                                                          lump_y=1.2e-3))
    sim.step()
    good = save_checkpoint(tmp / "good.npz", sim)
    raw = good.read_bytes()
    (tmp / "truncated.npz").write_bytes(raw[: len(raw) // 2])
    with zipfile.ZipFile(good) as z:                       # flip a byte inside the stored array 'u'
        info = z.getinfo("u.npy")
    off = info.header_offset + 30 + len(info.filename) + len(info.extra) + 200
    (tmp / "flipped.npz").write_bytes(raw[:off] + bytes([raw[off] ^ 0x55]) + raw[off + 1:])
    np.savez(tmp / "state.npz", **sim.state_arrays())
    _rewrite(good, tmp / "foreign.npz", meta=dict(format="other"))
    _rewrite(good, tmp / "version.npz", meta=dict(version=99))
    _rewrite(good, tmp / "shape.npz", arrays=dict(x=sim.x[:-1]))
    _rewrite(good, tmp / "nan.npz", arrays=dict(u=np.full_like(sim.u, np.nan)))
    _rewrite(good, tmp / "ids.npz", arrays=dict(ids=np.zeros(sim.nf, np.int64)))
    _rewrite(good, tmp / "scene.npz", meta=dict(scene=dict(sim.scene.to_dict(), nx=3)))
    flipped_phase = sim.fluid_props["phase"] ^ 1                       # as if built from other particles
    _rewrite(good, tmp / "custom.npz", arrays=dict(phase=flipped_phase))
    meta_cases = dict(meta_nf=dict(nf=str(sim.nf)), meta_nf_neg=dict(nf=-5), meta_nw=dict(nw=0.5),
                      meta_step=dict(step=1.5), meta_step_bool=dict(step=True), meta_eval=dict(evaluations=None),
                      meta_resort=dict(resort_pending="yes"), meta_scene=dict(scene=[1, 2]), meta_run=dict(run=[1]),
                      meta_t_end=dict(run=dict(t_end=-1.0)), meta_max_steps=dict(run=dict(max_steps="10")),
                      meta_counts=dict(run=dict(limiting_dt_counts={"acoustic": -1})),
                      meta_crit=dict(last_criterion=5),
                      scene_scale=dict(scene=dict(sim.scene.to_dict(), nx=4000, box_y=sim.scene.box_x)))
    for name, m in meta_cases.items():
        _rewrite(good, tmp / f"{name}.npz", meta=m)
    two = dict(contact_side=np.array([1, -1]), contact_drop=np.array([0]), contact_l=np.array([0, 1]),
               contact_g=np.array([2, 3]), **{f"contact_{k}": np.zeros((2, 2)) for k in ("p", "p_wall", "tangent",
                                                                                          "normal")})
    arr_cases = dict(dt0_neg=dict(dt0=np.float64(-1e-5)), dt0_nan=dict(dt0=np.float64(np.nan)),
                     dt0_str=dict(dt0=np.array("0.1")), last_dt_zero=dict(last_dt=np.float64(0.0)),
                     time_neg=dict(time=np.float64(-1.0)), phase_float=dict(phase=sim.fluid_props["phase"] * 1.0),
                     wall_float=dict(wall_colour=sim.wall_colour * 1.0), contact_part=dict(contact_side=np.array([1])),
                     contact_len=two, contact_idx=dict(two, contact_drop=np.array([0, 0]),
                                                       contact_l=np.array([0, 10 ** 6])),
                     young_2d=dict(young_integral=np.zeros((2, 2))))
    for name, a in arr_cases.items():
        _rewrite(good, tmp / f"{name}.npz", arrays=a)
    return tmp


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    return make_bad_files(tmp_path_factory.mktemp("bad"))


def run_case(argv, tmp, capsys):
    """main(argv) in-process: (exit code, stderr + stdout)."""
    argv = [a.replace("{tmp}", str(tmp)) for a in argv]
    try:
        rc = main(argv)
    except SystemExit as e:                                  # argparse errors exit with 2
        rc = e.code
    cap = capsys.readouterr()
    return rc, cap.err + cap.out


def test_at_least_thirty_distinct_bad_inputs():
    assert len(CASES) >= 30 and len({c[0] for c in CASES}) == len(CASES)


@pytest.mark.parametrize("argv, texts", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_gives_a_clear_error(argv, texts, bad_files, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                              # nothing may be written into the repository
    rc, text = run_case(argv, bad_files, capsys)
    assert rc not in (0, None)
    assert "Traceback" not in text
    errors = [ln for ln in text.splitlines() if "error:" in ln]
    assert len(errors) == 1, text                            # one error line (argparse adds its usage lines)
    for t in texts:
        assert t in errors[0], f"{t!r} not in {errors[0]!r}"
    assert not list(tmp_path.iterdir())                      # stopped before writing any output


def test_table_counts_an_escaped_exception_as_a_traceback(monkeypatch, tmp_path):
    from tests import bad_input_table as table

    def boom(argv):
        raise ZeroDivisionError("boom")
    monkeypatch.setattr(table, "main", boom)
    rc, msg, tb = table.run(["run"], tmp_path)
    assert tb and rc == "traceback (ZeroDivisionError)" and "ZeroDivisionError: boom" in msg
