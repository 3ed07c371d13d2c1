// Shared by the pages (twin.js, live.js): the opening view, off the mask view.
import * as THREE from 'three';

/** Turn the camera to look at the middle of ``object`` from where it stands, near enough that the
 * object's bounding sphere fills the narrower field of view, and orbit about that middle. */
export function fitView(camera, controls, object, fill = 0.85) {
  object.updateMatrixWorld(true);
  const sphere = new THREE.Box3().setFromObject(object, true).getBoundingSphere(new THREE.Sphere());
  const vertical = THREE.MathUtils.degToRad(camera.fov);
  const narrowest = Math.min(vertical, 2 * Math.atan(Math.tan(vertical / 2) * camera.aspect));
  const along = camera.position.clone().sub(sphere.center).normalize();
  camera.position.copy(sphere.center).addScaledVector(along, fill * sphere.radius / Math.sin(narrowest / 2));
  controls.target.copy(sphere.center);
  controls.update();
}
