#!/usr/bin/env python3
# trim_corpus.py CORPUS SEEDS BUDGET: keeps a merged corpus small enough to commit. The seeds
# (SEEDS, from make_seeds.sh; may be absent) go in as seed-NAME, a merged input equal to a seed
# is dropped, then the smallest merged inputs are kept while the folder stays within BUDGET
# bytes; the rest are removed.
import hashlib, os, shutil, sys
corpus, seeds, budget = sys.argv[1], sys.argv[2], int(sys.argv[3])
digest = lambda p: hashlib.sha1(open(p, 'rb').read()).hexdigest()
files = sorted((os.path.getsize(os.path.join(corpus, f)), f) for f in os.listdir(corpus))
seed_files = sorted(os.listdir(seeds)) if os.path.isdir(seeds) else []
seed_digests = {digest(os.path.join(seeds, f)) for f in seed_files}
used = 0
for f in seed_files:
    shutil.copyfile(os.path.join(seeds, f), os.path.join(corpus, 'seed-' + f))
    used += os.path.getsize(os.path.join(seeds, f))
for size, f in files:
    if f.startswith('seed-'):
        continue
    if f in seed_digests or used + size > budget:
        os.remove(os.path.join(corpus, f))
    else:
        used += size
