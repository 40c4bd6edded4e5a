# A tethermc campaign on Kubernetes: an Indexed Job whose pod I runs shard I of N
# (`tethermc run --shard I/N --resume`) into a shared volume, then a Job that merges the shards.
#
# Needs an image with the tethermc binary and /bin/sh, e.g. (after `cargo build --release`):
#   FROM debian:12-slim
#   COPY target/release/tethermc /usr/local/bin/tethermc
# and a PersistentVolumeClaim that every pod can mount at once (ReadWriteMany; with a
# ReadWriteOnce volume all pods must land on one node). Replace IMAGE below.
#
# 1. The campaign file, as a ConfigMap (its key is the file name the pods see):
#      kubectl create configmap tethermc-campaign --from-file=campaign.toml=campaigns/quickstart.toml
# 2. The volume and the shards (only the objects labelled part=run):
#      kubectl apply -f scripts/k8s-campaign.yaml -l tethermc/part=run
#      kubectl get pods -l job-name=tethermc-shards -w          # or: kubectl logs -f job/tethermc-shards
# 3. When every index has succeeded, the merge (labelled part=merge):
#      kubectl wait --for=condition=complete --timeout=24h job/tethermc-shards
#      kubectl apply -f scripts/k8s-campaign.yaml -l tethermc/part=merge
#      kubectl wait --for=condition=complete --timeout=1h job/tethermc-merge
#      kubectl logs job/tethermc-merge
#    (condition=complete never comes if the shard Job failed: `kubectl wait
#    --for=condition=failed job/tethermc-shards` sees that; the merge would then exit 2 naming the
#    missing shards.)
# 4. Results: /reports/<campaign name>/ on the volume (cases.parquet, summary.parquet,
#    series.parquet, traces/, manifest.json), as an unsharded `tethermc run` writes them.
#
# Resume: a pod that is evicted, preempted or killed stops cleanly on SIGTERM (finished cases are
# kept) and its replacement continues the shard with --resume. If the whole Job failed, fix the
# cause, `kubectl delete job tethermc-shards` and apply it again: shards that finished return at
# once, the others continue where they stopped. Changing the campaign file (the ConfigMap) or the
# image's tethermc version in between makes every shard refuse with exit 2.
#
# Exit codes of `tethermc run`: 0 all cases ran; 1 some cases did not run to their end (error,
# timeout, rejected: rows of the table, the shard is complete: counted as success below); 2 bad
# input (fails the Job at once, see podFailurePolicy); 4 another process writes the shard's
# directory (two pods of one index overlapping: retried); 130 interrupted (retried, resumes);
# anything else a failure (retried up to backoffLimit).
#
# The number of shards appears twice in the shard Job: `completions` and the SHARDS variable.
# Keep them equal (and parallelism <= completions). OUT must be the same in both Jobs.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: tethermc-reports
  labels:
    app.kubernetes.io/name: tethermc
    tethermc/part: run
spec:
  accessModes: [ReadWriteMany]
  # storageClassName: nfs-client     # a class that offers ReadWriteMany on your cluster
  resources:
    requests:
      storage: 20Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: tethermc-shards
  labels:
    app.kubernetes.io/name: tethermc
    tethermc/part: run
spec:
  completionMode: Indexed
  completions: 4                     # N: the number of shards (= SHARDS below)
  parallelism: 4                     # how many shards run at once
  backoffLimit: 8                    # retries over all indexes (exit 2 and disruptions excluded)
  # backoffLimitPerIndex: 2          # Kubernetes >= 1.29: retries per shard instead
  ttlSecondsAfterFinished: 604800    # keep the Job and its logs a week
  podFailurePolicy:
    rules:
      # Bad input (campaign file, or a resume that does not match): retrying cannot help.
      - action: FailJob
        onExitCodes:
          containerName: tethermc
          operator: In
          values: [2]
      # Evicted, preempted, node drained: retry without counting it against backoffLimit.
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
            status: "True"
  template:
    metadata:
      labels:
        app.kubernetes.io/name: tethermc
        tethermc/part: run
    spec:
      restartPolicy: Never           # required by podFailurePolicy; a failed pod is replaced
      terminationGracePeriodSeconds: 120   # time to stop cleanly after SIGTERM
      containers:
        - name: tethermc
          image: IMAGE                 # e.g. registry.example.org/tethermc:0.3.0
          env:
            - name: SHARDS
              value: "4"               # N: the same as completions
            - name: OUT
              value: /reports/quickstart
            - name: THREADS            # one worker per requested CPU
              valueFrom:
                resourceFieldRef:
                  containerName: tethermc
                  resource: requests.cpu
                  divisor: "1"
          # JOB_COMPLETION_INDEX (0 .. N-1) is set by Kubernetes in an Indexed Job.
          # sh is PID 1: it passes SIGTERM on to tethermc (which stops cleanly on it) and turns
          # exit 1 (some cases errored: rows of the table, the shard is complete) into success;
          # exit 3 (could not finish: a full volume) fails the pod, and its retry resumes.
          command:
            - /bin/sh
            - -c
            - |
              tethermc run /campaign/campaign.toml --out "$OUT" \
                --shard "$JOB_COMPLETION_INDEX/$SHARDS" --resume --quiet --threads "$THREADS" &
              pid=$!
              caught=0
              trap 'caught=1; kill -TERM "$pid" 2>/dev/null' TERM INT
              wait "$pid"; rc=$?
              while [ "$caught" = 1 ]; do
                caught=0; wait "$pid"; again=$?
                [ "$again" = 127 ] || rc=$again
              done
              echo "tethermc shard $JOB_COMPLETION_INDEX/$SHARDS exited $rc"
              if [ "$rc" -eq 1 ]; then
                echo "some cases errored or timed out (rows of the table); the shard is complete"
                exit 0
              fi
              exit "$rc"
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: reports
              mountPath: /reports
            - name: campaign
              mountPath: /campaign
              readOnly: true
      volumes:
        - name: reports
          persistentVolumeClaim:
            claimName: tethermc-reports
        - name: campaign
          configMap:
            name: tethermc-campaign
---
# Apply after `kubectl wait --for=condition=complete job/tethermc-shards` (step 3 above).
# `tethermc merge` checks that all N shards are complete and consistent and writes the campaign
# directory as an unsharded run would; exit 2 (with the names of the missing or inconsistent
# shards) fails the Job at once, exit 1 (some cases errored) is success.
apiVersion: batch/v1
kind: Job
metadata:
  name: tethermc-merge
  labels:
    app.kubernetes.io/name: tethermc
    tethermc/part: merge
spec:
  completions: 1
  backoffLimit: 2
  ttlSecondsAfterFinished: 604800
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: tethermc
          operator: In
          values: [2]
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
            status: "True"
  template:
    metadata:
      labels:
        app.kubernetes.io/name: tethermc
        tethermc/part: merge
    spec:
      restartPolicy: Never
      containers:
        - name: tethermc
          image: IMAGE
          env:
            - name: OUT
              value: /reports/quickstart
            - name: THREADS
              valueFrom:
                resourceFieldRef:
                  containerName: tethermc
                  resource: requests.cpu
                  divisor: "1"
          command:
            - /bin/sh
            - -c
            - |
              tethermc merge "$OUT" --threads "$THREADS"; rc=$?
              echo "tethermc merge exited $rc"
              if [ "$rc" -eq 1 ]; then exit 0; fi
              exit "$rc"
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
            limits:
              memory: 8Gi
          volumeMounts:
            - name: reports
              mountPath: /reports
      volumes:
        - name: reports
          persistentVolumeClaim:
            claimName: tethermc-reports
