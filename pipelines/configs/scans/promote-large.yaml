# The choice of a scans candidate (issue 14): `rocnet evaluate --config` with this file scores
# the newest @candidate of rocnet-scans-turn90 and the current @champion on the same 768
# validation pairs, and moves @champion to the candidate only when it registers more of them
# (recall at 5 deg, 0.05r; pipelines/promotion.py). The three larger validation sets: turned
# virtual scans, low overlap with independent samples, partial + noise, 256 pairs each of unseen
# generated shapes (datagen-val-large-{scans,lowoverlap,partial}.yaml). Sets of 64 to 77 pairs
# could not tell v9 from v10 (session 10). Every key is a field of EvalConfig.
model: models:/rocnet-scans-turn90@candidate
data: runs/scans/shards/val-large-scans,runs/scans/shards/val-large-lowoverlap,runs/scans/shards/val-large-partial
methods: [rocnet, fpfh_ransac]
promote: true
out: runs/scans/eval-promote-large
tracking_uri: sqlite:///runs/scans/mlruns.db
