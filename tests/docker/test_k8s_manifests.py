"""docker/k8s/, on paper: the manifests parse and agree with each other, with docs/deploy.md's
flags and with docker/cluster/nginx.conf. No cluster is needed (nor used).

Run by ctest: /usr/bin/python3 test_k8s_manifests.py --source REPO_ROOT [unittest args]

* Every YAML document of every file under docker/k8s/ parses (yaml.safe_load_all), and each is
  a kind that its apiVersion really has.
* The headless Service (clusterIP: None) is the StatefulSet's serviceName and selects its pods'
  labels, as do the other Services, the per-pod Services (one per replica, by
  statefulset.kubernetes.io/pod-name) and the PodDisruptionBudget.
* Ports agree: every probe's and Service's port names a port of the pod's containers; every
  Service exposes the gateway's port alone (one port: one ring); the gateway's nginx.conf
  listens there and proxies to the glint container's --port and --ws-port; every Ingress
  backend is a Service and port that exist; the advertised URLs' paths cover every replica.
* The glint container: flags only from docs/deploy.md's flag table; node id and advertised URL
  from the pod's name (downward API); every $(VAR) of its args defined; the PostgreSQL URL and
  password from the Secret that exists; probes on /api/config; requests of 2 cores and 2 GiB.
* The Ingresses hash on $glint_doc, which the controller ConfigMap's http-snippet defines by a
  map whose paths are docker/cluster/nginx.conf's; their body and timeout limits are the single
  node's.
* The CloudNativePG Cluster sits in its own file, under optional/, and says so.
* Where nginx is installed: the gateway's nginx.conf passes `nginx -t`.

Without PyYAML every test skips, saying so (as the nginx tests do without nginx).
"""
import os
import re
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True  # no __pycache__ in the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from nginx_util import (NGINX, NO_NGINX, directives, find, main_with_source,  # noqa: E402
                        nginx_parse, read_conf, seconds)

try:
    import yaml
except ImportError:  # Debian: python3-yaml
    yaml = None
NO_YAML = "PyYAML is not installed (apt-get install python3-yaml): docker/k8s/ not parsed"

SOURCE = None

# The kinds each apiVersion has (Kubernetes 1.25 and later; CloudNativePG's Cluster).
KINDS = {
    "v1": {"Namespace", "Secret", "ConfigMap", "Service", "ServiceAccount", "Pod",
           "PersistentVolumeClaim", "Endpoints", "LimitRange", "ResourceQuota"},
    "apps/v1": {"StatefulSet", "Deployment", "DaemonSet", "ReplicaSet"},
    "networking.k8s.io/v1": {"Ingress", "IngressClass", "NetworkPolicy"},
    "policy/v1": {"PodDisruptionBudget"},
    "batch/v1": {"Job", "CronJob"},
    "autoscaling/v2": {"HorizontalPodAutoscaler"},
    "postgresql.cnpg.io/v1": {"Cluster", "Backup", "ScheduledBackup", "Pooler"},
}


def read(rel):
    with open(os.path.join(SOURCE, rel)) as f:
        return f.read()


def manifests():
    """[(path relative to docker/k8s, document)] of every YAML file under docker/k8s/."""
    root = os.path.join(SOURCE, "docker", "k8s")
    out = []
    for folder, _, files in sorted(os.walk(root)):
        for name in sorted(files):
            if not name.endswith((".yaml", ".yml")):
                continue
            path = os.path.join(folder, name)
            with open(path) as f:
                for doc in yaml.safe_load_all(f):
                    if doc is not None:
                        out.append((os.path.relpath(path, root), doc))
    return out


def deploy_flags():
    deploy = read("docs/deploy.md")
    table = deploy[deploy.index("\n## Flags"):]
    return set(re.findall(r"(?m)^\| `(--[\w-]+)", table))


def flag_values(argv):
    out = {}
    for i, a in enumerate(argv):
        if a.startswith("--"):
            out[a] = argv[i + 1] if i + 1 < len(argv) and not argv[i + 1].startswith("--") else None
    return out


def map_entries(tree, source, target):
    (entries,) = [c for _, a, c in find(tree, "map") if a == [source, target]]
    return {d: a[0] for d, a, _ in entries}


@unittest.skipUnless(yaml, NO_YAML)
class K8sManifests(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        cls.docs = manifests()

    def of_kind(self, kind):
        return [d for _, d in self.docs if d["kind"] == kind]

    def one(self, kind, name=None):
        found = [d for d in self.of_kind(kind) if name is None or d["metadata"]["name"] == name]
        self.assertEqual(len(found), 1, (kind, name, [d["metadata"]["name"] for d in found]))
        return found[0]

    def statefulset(self):
        return self.one("StatefulSet", "glint")

    def pod(self):
        return self.statefulset()["spec"]["template"]

    def container(self, name):
        (c,) = [c for c in self.pod()["spec"]["containers"] if c["name"] == name]
        return c

    def pod_ports(self):
        """{port name or number (as text): containerPort} over the pod's containers."""
        out = {}
        for c in self.pod()["spec"]["containers"]:
            for p in c.get("ports", []):
                out[p["name"]] = p["containerPort"]
                out[str(p["containerPort"])] = p["containerPort"]
        return out

    def glint_args(self):
        return flag_values(self.container("glint")["args"])

    def gateway_tree(self):
        conf = self.one("ConfigMap", "glint-gateway")["data"]["nginx.conf"]
        return conf, nginx_parse(conf)

    # ---- every document -------------------------------------------------------------------

    def test_every_document_is_a_real_kind(self):
        self.assertTrue(self.docs)
        for path, doc in self.docs:
            self.assertIn(doc.get("apiVersion"), KINDS, path)
            self.assertIn(doc.get("kind"), KINDS[doc["apiVersion"]], (path, doc.get("kind")))
            self.assertTrue(doc.get("metadata", {}).get("name"), path)
            if doc["kind"] != "Namespace":
                self.assertTrue(doc["metadata"].get("namespace"), (path, doc["metadata"]))

    def test_namespaces(self):
        namespace = self.one("Namespace")["metadata"]["name"]
        for path, doc in self.docs:
            if doc["kind"] == "Namespace":
                continue
            if path.startswith("controller" + os.sep):   # the ingress controller's own
                self.assertEqual(doc["metadata"]["namespace"], "ingress-nginx", path)
            else:
                self.assertEqual(doc["metadata"]["namespace"], namespace, path)
        # The folder applies in file order: the namespace first.
        top = sorted(p for p, _ in self.docs if os.sep not in p)
        self.assertEqual(dict(self.docs)[top[0]]["kind"], "Namespace")

    # ---- the StatefulSet and its Services ---------------------------------------------------

    def test_headless_service_governs_the_statefulset(self):
        sts = self.statefulset()
        labels = self.pod()["metadata"]["labels"]
        self.assertEqual(sts["spec"]["replicas"], 3)
        self.assertLessEqual(sts["spec"]["selector"]["matchLabels"].items(), labels.items())
        headless = [s for s in self.of_kind("Service") if s["spec"].get("clusterIP") == "None"]
        self.assertEqual(len(headless), 1)
        (headless,) = headless
        self.assertEqual(sts["spec"]["serviceName"], headless["metadata"]["name"])
        self.assertEqual(headless["metadata"]["name"], "glint-nodes")
        self.assertLessEqual(headless["spec"]["selector"].items(), labels.items())

    def test_services_select_the_pods_and_expose_only_the_gateway(self):
        labels = self.pod()["metadata"]["labels"]
        ports = self.pod_ports()
        gateway_port = self.container("gateway")["ports"][0]["containerPort"]
        replicas = self.statefulset()["spec"]["replicas"]
        per_pod = set()
        for svc in self.of_kind("Service"):
            selector = dict(svc["spec"]["selector"])
            pod_name = selector.pop("statefulset.kubernetes.io/pod-name", None)
            self.assertLessEqual(selector.items(), labels.items(), svc["metadata"]["name"])
            if pod_name is not None:
                self.assertEqual(svc["metadata"]["name"], pod_name)
                per_pod.add(pod_name)
            # One port, the gateway's: WebSocket and REST on one ring.
            (port,) = svc["spec"]["ports"]
            self.assertEqual(port["port"], 8090, svc["metadata"]["name"])
            self.assertEqual(ports[str(port["targetPort"])], gateway_port)
        self.assertEqual(per_pod, {"glint-%d" % i for i in range(replicas)})
        cluster_ip = self.one("Service", "glint")
        self.assertEqual(cluster_ip["spec"].get("type", "ClusterIP"), "ClusterIP")
        pdb = self.one("PodDisruptionBudget")
        self.assertLessEqual(pdb["spec"]["selector"]["matchLabels"].items(), labels.items())

    def test_probes_and_ports_agree(self):
        for c in self.pod()["spec"]["containers"]:
            own = {p["name"]: p["containerPort"] for p in c.get("ports", [])}
            own.update({str(p): p for p in own.values()})
            for probe in ("readinessProbe", "livenessProbe", "startupProbe"):
                if probe not in c:
                    continue
                spec = c[probe].get("httpGet") or c[probe].get("tcpSocket")
                self.assertIn(str(spec["port"]), own, (c["name"], probe))
                if "httpGet" in c[probe]:
                    self.assertEqual(c[probe]["httpGet"]["path"], "/api/config", (c["name"], probe))
            self.assertIn("readinessProbe", c, c["name"])
            self.assertIn("livenessProbe", c, c["name"])
        # glint's own probes ask glint; the gateway's readiness asks glint through the gateway.
        glint = self.container("glint")
        args = self.glint_args()
        glint_ports = {p["name"]: p["containerPort"] for p in glint["ports"]}
        self.assertEqual(glint_ports[glint["readinessProbe"]["httpGet"]["port"]],
                         int(args["--port"]))
        self.assertEqual(sorted(glint_ports.values()),
                         sorted([int(args["--port"]), int(args["--ws-port"])]))

    def test_gateway_routes_to_glint_s_two_ports(self):
        args = self.glint_args()
        text, tree = self.gateway_tree()
        (server,) = [c for _, _, c in find(tree, "server") if c is not None]
        listens = [a[0] for a in directives(server, "listen")]
        gateway = self.container("gateway")
        self.assertEqual(listens, [str(p["containerPort"]) for p in gateway["ports"]])
        locations = {tuple(a): c for d, a, c in server if d == "location"}
        for key in (("/ws/",), ("=", "/ws")):
            self.assertEqual(directives(locations[key], "proxy_pass"),
                             [["http://127.0.0.1:%s" % args["--ws-port"]]], key)
            headers = {a[0].lower(): a[1] for a in directives(locations[key], "proxy_set_header")}
            self.assertEqual(headers.get("upgrade"), "$http_upgrade")
            self.assertGreaterEqual(seconds(directives(locations[key],
                                                       "proxy_read_timeout")[0][0]), 3600)
        self.assertEqual(directives(locations[("/",)], "proxy_pass"),
                         [["http://127.0.0.1:%s" % args["--port"]]])
        self.assertTrue(directives(locations[("/nodes/",)], "rewrite"))
        # The single node's body limit, so the Ingress's 32m is not cut to nginx's 1m here.
        single = nginx_parse(read_conf(os.path.join(SOURCE, "docker", "nginx.conf"),
                                       os.path.join(SOURCE, "docker")))
        self.assertEqual([a for _, a, _ in find(tree, "client_max_body_size")],
                         [a for _, a, _ in find(single, "client_max_body_size")])
        # Mounted where the image's nginx reads it.
        mounts = {m["name"]: m for m in gateway["volumeMounts"]}
        volumes = {v["name"]: v for v in self.pod()["spec"]["volumes"]}
        (conf_mount,) = [m for m in mounts.values() if m["mountPath"] == "/etc/nginx/nginx.conf"]
        self.assertEqual(volumes[conf_mount["name"]]["configMap"]["name"], "glint-gateway")
        self.assertEqual(conf_mount["subPath"], "nginx.conf")
        # Its pid and temporary files where it may write (a read-only root).
        self.assertTrue(gateway["securityContext"].get("readOnlyRootFilesystem"))
        writable = {m["mountPath"] for m in mounts.values() if not m.get("readOnly")}
        for _, a, _ in find(tree, "pid") + [x for x in find(tree, "client_body_temp_path")]:
            self.assertTrue(any(a[0].startswith(w + "/") for w in writable), a)

    # ---- the glint container ----------------------------------------------------------------

    def test_glint_flags_are_documented(self):
        glint = self.container("glint")
        self.assertEqual(glint["command"], ["/opt/glint/build/cli/glint", "serve"])
        flags = set(a for a in glint["args"] if a.startswith("--"))
        self.assertLessEqual(flags, deploy_flags(), "flags not in docs/deploy.md's flag table")

    def test_node_id_and_advertised_url_from_the_pod_name(self):
        glint = self.container("glint")
        args = self.glint_args()
        env = {e["name"]: e for e in glint["env"]}
        # Every $(VAR) is defined in the container's env (else Kubernetes leaves it as it is).
        for var in re.findall(r"\$\((\w+)\)", " ".join(glint["args"])):
            self.assertIn(var, env, var)
        (pod_var,) = re.fullmatch(r"\$\((\w+)\)", args["--node-id"]).groups()
        self.assertEqual(env[pod_var]["valueFrom"]["fieldRef"]["fieldPath"], "metadata.name")
        m = re.fullmatch(r"\$\((\w+)\)/nodes/\$\((\w+)\)", args["--advertise-url"])
        self.assertTrue(m, args["--advertise-url"])
        public_var, node_var = m.groups()
        self.assertEqual(node_var, pod_var)
        public = env[public_var]["value"]
        self.assertEqual(args["--origin"], "$(%s)" % public_var)   # the origin browsers send
        host = re.fullmatch(r"https?://([^/:]+)(:\d+)?", public).group(1)
        # The advertised URLs' paths: each replica's, on that host, to that pod's Service.
        replicas = self.statefulset()["spec"]["replicas"]
        routes = {}
        for ing in self.of_kind("Ingress"):
            for rule in ing["spec"]["rules"]:
                self.assertEqual(rule["host"], host)
                for p in rule["http"]["paths"]:
                    routes[p["path"]] = p["backend"]["service"]["name"]
        sts_name = self.statefulset()["metadata"]["name"]
        for i in range(replicas):
            pod = "%s-%d" % (sts_name, i)
            self.assertEqual(routes.get("/nodes/%s/" % pod), pod)
            self.assertEqual(routes.get("/nodes/%s/ws/" % pod), pod)

    def test_the_database_comes_from_a_secret(self):
        glint = self.container("glint")
        args = self.glint_args()
        env = {e["name"]: e for e in glint["env"]}
        (store_var,) = re.fullmatch(r"\$\((\w+)\)", args["--store"]).groups()
        secrets = {s["metadata"]["name"]: s for s in self.of_kind("Secret")}
        for var in (store_var, "PGPASSWORD"):
            ref = env[var]["valueFrom"]["secretKeyRef"]
            self.assertIn(ref["name"], secrets, var)
            self.assertIn(ref["key"], secrets[ref["name"]]["stringData"], var)
        url_ref = env[store_var]["valueFrom"]["secretKeyRef"]
        url = secrets[url_ref["name"]]["stringData"][url_ref["key"]]
        self.assertTrue(url.startswith("postgresql://"), url)
        self.assertNotRegex(url, r"//[^/@]*:[^/@]*@", "the URL names a password")
        # The owner token: one Secret, mounted as DATA/owner-token in every pod.
        data = args["--data"]
        (owner,) = [m for m in glint["volumeMounts"] if m["mountPath"] == data + "/owner-token"]
        volumes = {v["name"]: v for v in self.pod()["spec"]["volumes"]}
        self.assertIn(volumes[owner["name"]]["secret"]["secretName"], secrets)

    def test_resources(self):
        requests = self.container("glint")["resources"]["requests"]
        self.assertEqual(str(requests["cpu"]), "2")
        self.assertEqual(requests["memory"], "2Gi")
        for c in self.pod()["spec"]["containers"]:
            self.assertIn("requests", c["resources"], c["name"])
            self.assertIn("memory", c["resources"].get("limits", {}), c["name"])

    # ---- the Ingresses and the controller ---------------------------------------------------

    def test_ingresses_hash_on_the_document_the_controller_defines(self):
        ingresses = self.of_kind("Ingress")
        self.assertTrue(ingresses)
        keys = {i["metadata"]["annotations"]["nginx.ingress.kubernetes.io/upstream-hash-by"]
                for i in ingresses}
        self.assertEqual(len(keys), 1, keys)    # one backend, one ring: one key
        (key,) = keys
        (var,) = re.fullmatch(r"\$(\w+)", key).groups()
        controller = self.one("ConfigMap", "ingress-nginx-controller")
        snippet = nginx_parse(controller["data"]["http-snippet"])
        entries = map_entries(snippet, "$uri", "$" + var)
        cluster = nginx_parse(read_conf(os.path.join(SOURCE, "docker", "cluster", "nginx.conf"),
                                        os.path.join(SOURCE, "docker")))
        same = map_entries(cluster, "$uri", "$glint_doc")
        self.assertEqual({k: v for k, v in entries.items() if k != "default"},
                         {k: v for k, v in same.items() if k != "default"})
        # No document: a random key (the controller's hash has no round robin for "").
        self.assertEqual(entries["default"], "$request_id")
        # Every Ingress goes to Services that exist, on ports they have.
        services = {s["metadata"]["name"]: s for s in self.of_kind("Service")}
        for ing in ingresses:
            self.assertEqual(ing["spec"]["ingressClassName"], "nginx")
            for rule in ing["spec"]["rules"]:
                for p in rule["http"]["paths"]:
                    backend = p["backend"]["service"]
                    self.assertIn(backend["name"], services)
                    names = {q.get("name") for q in services[backend["name"]]["spec"]["ports"]}
                    self.assertIn(backend["port"]["name"], names)

    def test_ingress_limits_are_the_single_node_s(self):
        ann = {i["metadata"]["name"]: i["metadata"]["annotations"] for i in self.of_kind("Ingress")}
        single = nginx_parse(read_conf(os.path.join(SOURCE, "docker", "nginx.conf"),
                                       os.path.join(SOURCE, "docker")))
        api = find(single, "location", "/api/")[0][2]
        ws = find(single, "location", "=", "/ws")[0][2]
        rest, live = ann["glint"], ann["glint-ws"]
        prefix = "nginx.ingress.kubernetes.io/"
        self.assertEqual(rest[prefix + "proxy-body-size"], "32m")
        self.assertEqual(int(rest[prefix + "proxy-read-timeout"]),
                         seconds(directives(api, "proxy_read_timeout")[0][0]))
        self.assertEqual(int(live[prefix + "proxy-read-timeout"]),
                         seconds(directives(ws, "proxy_read_timeout")[0][0]))
        (zone_rate,) = [a for _, a, _ in find(single, "limit_req_zone")]
        self.assertIn("rate=%sr/s" % rest[prefix + "limit-rps"], zone_rate)
        (limit_req,) = directives(api, "limit_req")
        burst = int(rest[prefix + "limit-rps"]) * int(rest[prefix + "limit-burst-multiplier"])
        self.assertIn("burst=%d" % burst, limit_req)
        self.assertEqual(rest[prefix + "limit-connections"], directives(api, "limit_conn")[0][1])
        self.assertEqual(live[prefix + "limit-connections"], directives(ws, "limit_conn")[0][1])
        controller = self.one("ConfigMap", "ingress-nginx-controller")["data"]
        http_block = find(single, "http")[0][2]

        def single_value(name):
            return " ".join(directives(http_block, name)[0])
        self.assertEqual(controller["client-header-timeout"] + "s",
                         single_value("client_header_timeout"))
        self.assertEqual(controller["client-body-timeout"] + "s",
                         single_value("client_body_timeout"))
        self.assertEqual(controller["large-client-header-buffers"],
                         single_value("large_client_header_buffers"))
        self.assertEqual(controller["proxy-body-size"], single_value("client_max_body_size"))
        # Its access log keeps no query string either.
        log = controller["log-format-upstream"]
        self.assertIn("$uri", log)
        for leak in ("$request ", "$request\"", "$request_uri", "$args", "$query_string",
                     "$http_referer", "$http_authorization"):
            self.assertNotIn(leak, log + " ")

    def test_cloudnativepg_is_optional_and_alone(self):
        clusters = [(p, d) for p, d in self.docs if d["kind"] == "Cluster"]
        self.assertEqual(len(clusters), 1)
        ((path, cluster),) = clusters
        self.assertTrue(path.startswith("optional" + os.sep), path)
        self.assertEqual([d for p, d in self.docs if p == path], [cluster])   # its own file
        self.assertIn("OPTIONAL", read(os.path.join("docker", "k8s", path)))
        self.assertEqual(cluster["spec"]["bootstrap"]["initdb"]["database"], "glint")

    def test_no_comment_points_outside_the_repository(self):
        for folder, _, files in os.walk(os.path.join(SOURCE, "docker", "k8s")):
            for name in files:
                with open(os.path.join(folder, name)) as f:
                    self.assertNotIn("../shared", f.read(), name)

    # ---- the gateway, run through nginx -t ---------------------------------------------------

    @unittest.skipUnless(NGINX, NO_NGINX)
    def test_gateway_nginx_t(self):
        text, _ = self.gateway_tree()
        with tempfile.TemporaryDirectory() as tmp:
            # Its pid and temporary folders (all in /tmp) made this test's, so that nginx runs as
            # this user; the rest as it is.
            text = text.replace("/tmp/", tmp + "/")
            path = os.path.join(tmp, "nginx.conf")
            with open(path, "w") as f:
                f.write(text)
            proc = subprocess.run([NGINX, "-t", "-p", tmp, "-e", os.path.join(tmp, "startup.log"),
                                   "-c", path], capture_output=True, text=True, timeout=60)
            self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)


if __name__ == "__main__":
    main_with_source(sys.modules[__name__])
