// The table of subcommands, once: DIMKIT_COMMAND(name, Type, summary) for each, in the order
// `dimkit --help` lists them. Each Type has a TypeArgs struct (apps/args.h), its flags
// AddTypeFlags (apps/<name>_flags.cc, linked into the light command line) and RunType (the work,
// apps/<name>_command.cc). Including this file with DIMKIT_COMMAND defined expands the list.
DIMKIT_COMMAND("synth", Synth, "generate a synthetic scene with exact truth")
DIMKIT_COMMAND("coregister", Coregister, "GCP bundle co-registration of images to the Lidar")
DIMKIT_COMMAND("gt", Gt, "ground-truth depth maps from Lidar")
DIMKIT_COMMAND("match", Match, "multi-view depth (or height) map of a reference image")
DIMKIT_COMMAND("stereo", Stereo, "disparity map of a rectified pair")
DIMKIT_COMMAND("fuse", Fuse, "late fusion: pairwise two-view depth maps of a reference, fused")
DIMKIT_COMMAND("export-pairs", ExportPairs, "epipolar training pairs with disparity GT and occlusion masks")
DIMKIT_COMMAND("convert", Convert, "point cloud to LAS 1.4 (decompresses LAZ) or PLY/PCD/XYZ")
DIMKIT_COMMAND("import", Import, "a scene from COLMAP or MicMac orientations")
DIMKIT_COMMAND("mosaic", Mosaic, "join the tiles of dimkit match --tile into one raster")
DIMKIT_COMMAND("dsm", Dsm, "a DSM on a map grid from depth / height maps or Lidar")
DIMKIT_COMMAND("workflow", Workflow, "a Snakemake workflow of the stages for a block (local or Slurm)")
DIMKIT_COMMAND("eval", Eval, "metrics of one prediction against ground truth")
DIMKIT_COMMAND("report", Report, "compare many eval runs in one report (HTML, Markdown, CSV)")
DIMKIT_COMMAND("info", Info, "describe a scene, point cloud, raster or camera file")
DIMKIT_COMMAND("demo", Demo, "the whole pipeline on the embedded sample")
