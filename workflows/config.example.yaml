# ratbody's Snakemake workflow: copy this file, edit the paths, then
#   snakemake -s workflows/Snakefile --configfile my_study.yaml --cores 2
sessions: /data/study/sessions   # one sub-folder per session (workflows/README.md says what goes in one)
out: /data/study/ratbody         # predictions/<session>/, overlays/<session>/, logs/, lists/
ratbody: ratbody                 # the tool: on PATH, or a path such as build/ratbody
model: ""                        # "" : the shipped pretrained model (assets/models/MODEL_CARD.md); or a file from `ratbody train`
map: assets/maps/dannce_mouse22.json  # the keypoint map of every session without its own map.json
meshes: true                     # whole surfaces too (predict --meshes); overlays need them
frames: ""                       # "A:B": only those frames (a trial on part of each file); "" : all
shards: 0                        # 0: one predict job per session; N: N jobs of `predict --sessions LIST --shard I/N`
predict_options: ""              # more options for every predict, e.g. "--backend ref --smooth-keypoints auto"
overlay_options: ""              # more options for every overlay, e.g. "--stills 5 --opacity 0.4"
