joint: j.yaml
scans:
  bones:
    - {bone: a, scan: a.xyz}
    - {bone: a, scan: b.xyz}
export: {profile: ebm, formats: [obj]}
