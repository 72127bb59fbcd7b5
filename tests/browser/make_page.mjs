// Puts a replay JSON file into the viewer template, as `headstart replay --format html` does.
//   node make_page.mjs TEMPLATE.html REPLAY.json OUT.html
import { readFileSync, writeFileSync } from "node:fs";

const [template, data, out] = process.argv.slice(2);
if (!out) {
  console.error("usage: node make_page.mjs TEMPLATE.html REPLAY.json OUT.html");
  process.exit(2);
}
const marker = "/*HEADSTART_REPLAY_DATA*/";
const page = readFileSync(template, "utf8");
if (page.indexOf(marker) < 0) {
  console.error(template + ": no " + marker + " marker");
  process.exit(2);
}
// "</" inside a script element would end it: JSON allows "<\/" for the same characters.
const json = readFileSync(data, "utf8").replace(/<\//g, "<\\/");
writeFileSync(out, page.replace(marker, () => json));
