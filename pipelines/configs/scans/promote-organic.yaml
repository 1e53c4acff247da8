# The choice of a scans candidate from session 18 on (issue 14): promote-large.yaml's 768 pairs
# of primitive shapes with the 512 of organic shapes beside them
# (datagen-val-organic-{scans,lowoverlap}.yaml: turned virtual scans and low overlap of unseen
# detailed, asymmetric shapes, nearer to the real scans the model is for). `rocnet evaluate
# --config` with this file scores the newest @candidate of rocnet-scans-turn90 and the current
# @champion on the same 1,280 pairs, and moves @champion to the candidate only when it registers
# more of them (recall at 5 deg, 0.05r; pipelines/promotion.py). Chosen before v14 was measured.
model: models:/rocnet-scans-turn90@candidate
data: runs/scans/shards/val-large-scans,runs/scans/shards/val-large-lowoverlap,runs/scans/shards/val-large-partial,runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap
methods: [rocnet, fpfh_ransac]
promote: true
out: runs/scans/eval-promote-organic
tracking_uri: sqlite:///runs/scans/mlruns.db
