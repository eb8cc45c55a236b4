# Written by `dimkit workflow`. Every rule runs a dimkit command: edit config.yaml, not this.
#   cd THIS_FOLDER && snakemake --cores 4         # this machine
#   cd THIS_FOLDER && snakemake --jobs 100 --cluster "sbatch --parsable --cpus-per-task={threads} \
#       --mem={resources.mem_mb} --time={resources.runtime}" --cluster-cancel scancel   # Slurm
#   (Snakemake >= 7.19 also has --slurm; it needs Slurm's accounting, sacct and sacctmgr.)
import os
configfile: os.path.join(workflow.basedir, "config.yaml")
workdir: workflow.basedir

# Image ids hold no "/" (formats.md), tiles are X0_Y0_W_H: match/{image}.tif never matches a tile.
wildcard_constraints:
    image="[^/]+",
    tile="[0-9]+_[0-9]+_[0-9]+_[0-9]+"

# Every path and id is quoted ({x:q}): a block under a folder with spaces runs. The one
# unquoted field, match_args, is shell words by design (`dimkit workflow` checked them).

# Joining tiles, scoring and the report take seconds: they run where Snakemake runs, not as
# cluster jobs.
localrules: all, mosaic, eval, report

DIMKIT = config["dimkit"]
SCENE = config["scene"]
IMAGES = list(config["images"].keys())
STAGES = config["stages"]
JOB = config["jobs"]

def est(stage, key):
    return lambda wildcards: config["images"][wildcards.image][stage][key]

def tile_files(wildcards):
    tiles = config["images"][wildcards.image]["tiles"]
    return expand("match/tiles/{image}/{tile}.tif", image=wildcards.image, tile=tiles)

# The scene the later stages use: the co-registered one when that stage runs.
CAMERAS = "coregister/scene.json" if "coregister" in STAGES else SCENE

def targets():
    if "report" in STAGES:
        return ["report/report.html"]
    if "eval" in STAGES:
        return expand("eval/{image}.json", image=IMAGES)
    if "match" in STAGES:
        return expand("match/{image}.tif", image=IMAGES)
    if "gt" in STAGES:
        return expand("gt/{image}/{image}/depth.tif", image=IMAGES)
    return ["coregister/scene.json"]

rule all:
    input: targets()

rule coregister:
    input: SCENE
    output: "coregister/scene.json"
    log: "logs/coregister.log"
    threads: JOB["coregister"]["threads"]
    resources: mem_mb=JOB["coregister"]["mem_mb"], runtime=JOB["coregister"]["runtime"]
    shell: "{DIMKIT:q} -q --threads {threads} coregister {input:q} --out {output:q} > {log:q} 2>&1"

rule gt:
    input: CAMERAS
    output: "gt/{image}/{image}/depth.tif"
    log: "logs/gt/{image}.log"
    threads: JOB["threads"]
    resources: mem_mb=est("gt", "mem_mb"), runtime=est("gt", "runtime")
    params: dir=lambda wildcards: "gt/" + wildcards.image
    shell: "{DIMKIT:q} -q --threads {threads} gt {input:q} --out {params.dir:q} --images {wildcards.image:q} > {log:q} 2>&1"

if config["tiles"]:
    rule match_tile:
        input: CAMERAS
        output: "match/tiles/{image}/{tile}.tif"
        log: "logs/match/{image}_{tile}.log"
        threads: JOB["threads"]
        resources: mem_mb=est("match", "mem_mb"), runtime=est("match", "runtime")
        params:
            window=lambda wildcards: wildcards.tile.replace("_", ","),
            extra=config["match_args"]
        shell: "{DIMKIT:q} -q --threads {threads} match {input:q} --ref {wildcards.image:q} --tile {params.window} "
               "--tile-margin {config[tile_margin]} --out {output:q} {params.extra} > {log:q} 2>&1"

    rule mosaic:
        input: tile_files
        output: "match/{image}.tif"
        log: "logs/mosaic/{image}.log"
        resources: mem_mb=JOB["light"]["mem_mb"], runtime=JOB["light"]["runtime"]
        shell: "{DIMKIT:q} -q mosaic {input:q} --out {output:q} > {log:q} 2>&1"
else:
    rule match:
        input: CAMERAS
        output: "match/{image}.tif"
        log: "logs/match/{image}.log"
        threads: JOB["threads"]
        resources: mem_mb=est("match", "mem_mb"), runtime=est("match", "runtime")
        params:
            extra=config["match_args"]
        shell: "{DIMKIT:q} -q --threads {threads} match {input:q} --ref {wildcards.image:q} --out {output:q} "
               "{params.extra} > {log:q} 2>&1"

rule eval:
    input: pred="match/{image}.tif", gt="gt/{image}/{image}/depth.tif"
    output: "eval/{image}.json"
    log: "logs/eval/{image}.log"
    resources: mem_mb=JOB["light"]["mem_mb"], runtime=JOB["light"]["runtime"]
    shell: "{DIMKIT:q} -q eval --pred {input.pred:q} --gt {input.gt:q} --gsd {config[gsd]} --label {wildcards.image:q} "
           "--json {output:q} > {log:q} 2>&1"

rule report:
    input: expand("eval/{image}.json", image=IMAGES)
    output: "report/report.html"
    log: "logs/report.log"
    resources: mem_mb=JOB["light"]["mem_mb"], runtime=JOB["light"]["runtime"]
    shell: "{DIMKIT:q} -q report --out report {input:q} > {log:q} 2>&1"
