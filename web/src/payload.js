// The page's data: a JSON object whose arrays travel as base64 of little-endian typed arrays
// (viz/viewer.h writes them). Decoding failures name the field, so a broken page says what broke.

export function decodeBase64(text, Type, field) {
  let bin;
  try {
    bin = atob(text);
  } catch (e) {
    throw new Error(`pointmaml page data: field '${field}': expected base64, got ${text.length} characters that are not`);
  }
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; ++i) bytes[i] = bin.charCodeAt(i);
  if (bytes.length % Type.BYTES_PER_ELEMENT !== 0) {
    throw new Error(`pointmaml page data: field '${field}': expected a multiple of ${Type.BYTES_PER_ELEMENT} bytes, got ${bytes.length}`);
  }
  return new Type(bytes.buffer, 0, bytes.length / Type.BYTES_PER_ELEMENT);
}

export function encodeBase64(array) {
  const bytes = new Uint8Array(array.buffer, array.byteOffset, array.byteLength);
  let bin = '';
  const chunk = 0x8000;  // String.fromCharCode's argument count is limited
  for (let i = 0; i < bytes.length; i += chunk) bin += String.fromCharCode.apply(null, bytes.subarray(i, i + chunk));
  return btoa(bin);
}

// Decodes `field` of `data` as `Type` with `per` values per point of `n` points; null when absent.
export function pointArray(data, field, Type, n, per = 1) {
  if (data[field] === undefined || data[field] === null) return null;
  const a = decodeBase64(data[field], Type, field);
  if (a.length !== n * per) {
    throw new Error(`pointmaml page data: field '${field}': expected ${n * per} values (${n} points × ${per}), got ${a.length}`);
  }
  return a;
}

export const NO_LABEL = 65535;
